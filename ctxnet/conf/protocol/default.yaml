# The paper's sequence protocol (ctxnet.protocol.ProtocolConfig; typed by a structured
# config, so a wrong type fails when the config is composed). Shared by evaluate.py,
# train.py (which uses no outer folds: it scores one held-out split) and the benchmarks.
defaults:
  - schema
  - _self_

_target_: ctxnet.protocol.ProtocolConfig
n_folds: 10          # stratified outer folds
n_repeats: 20        # R: object draws per movement sequence
inner_folds: 3       # OCtx's inner cross-validation on the training part
seed: ${seed}        # the top-level seed
selection_ratio: 0.5 # mutual-information selection keeps this share of features (scikit-learn cells)
standardize: true    # box pipelines standardise (scikit-learn cells; CtxNet scales inside its network)
max_exhaustive: 5000 # OCtx: exhaustive search up to this many feasible bindings, else EA
search_params: {}    # evolutionary-algorithm parameters (ctxnet.boxes.EAParams)
reuse: true          # fit each box class set once per training part (results identical)
cv: windows          # windows (the paper's window-level folds) | repetitions (one fold per
                     # repetition; every inner split grouped by repetition too)
