# ctxnet_ensemble with CtxNet's input feature set chosen in every fit by OCtx's inner
# validation (ctxnet.models.inputs): the DWT + time-domain set side by side, or the
# time-domain set alone, whichever gives the higher mean inner SqCov of its best binding
# (ties: the first). Twice the selection trainings of ctxnet_ensemble; OCtx only
# (evaluate.py methods=[octx]; train.py method=octx). The benchmark's CtxNet in sessions
# 10-18 (since session 19 ctxnet_auto, the same fits under window CV): ahead of the best
# baseline in all four real settings over all folds (error ratios 0.50, 0.90, 0.73, 0.79;
# README); its cells of the 10-subject contraction_intensity run
# took 28.3-30.0 min in session 13 (43.1 min in session 9): inside the 30-minute budget.
#   python evaluate.py model@networks.ctxnet=ctxnet_inputs 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet
  - /features@features.dwt_td: dwt_td
  - /features@features.td: td
  - _self_
dense_step: 100          # as conf/model/ctxnet_dense.yaml
final_epochs: selected   # as conf/model/ctxnet_ensemble.yaml
n_members: 3
