# python evaluate.py data=contraction_intensity structure=signalset3 data.classes=[2,3,4,5,6,7]
# Every selected subject x base classifier x method x outer fold (the paper's protocol).
defaults:
  - data: synthetic
  - structure: signalset3
  - features: dwt
  - model@networks.ctxnet: ctxnet   # CtxNet, used when `ctxnet` is in classifiers
  - encoder: mlp                    # CtxNet's encoder (conf/encoder/)
  - trainer: default                # CtxNet's Lightning Trainer (conf/trainer/)
  - _self_

subjects: null                       # e.g. [S1,S2] or [1,2]; null = all
classifiers: [svl, svr, nb, nn, rf]  # the paper's base classifiers; add ctxnet for CtxNet
methods: [plain, rctx, octx]         # numbered 1, 2, 3 in the tables
n_jobs: 1                            # outer folds in parallel (results identical)
correction: holm                     # FWER correction (statsmodels name): holm, hommel, ...
alpha: 0.05
out_dir: outputs/evaluate/${hydra:runtime.choices.data}-${hydra:runtime.choices.structure}

protocol:
  _target_: ctxnet.protocol.runner.ProtocolConfig
  n_folds: 10          # stratified outer folds
  n_repeats: 20        # R: object draws per movement sequence
  inner_folds: 3       # OCtx's inner cross-validation on the training part
  seed: 0
  selection_ratio: 0.5 # mutual-information selection keeps this share of features
  standardize: true
  max_exhaustive: 5000 # OCtx: exhaustive search up to this many feasible bindings, else EA
  search_params: {}    # evolutionary-algorithm parameters (ctxnet.boxes.EAParams)
  reuse: true          # fit each box class set once per training part

hydra:
  run:
    dir: ${out_dir}
  sweep:
    dir: multirun/evaluate
  job:
    chdir: false
