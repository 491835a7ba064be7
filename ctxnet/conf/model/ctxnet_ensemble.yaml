# ctxnet_dense with the two levers that moved the development subjects in session 7
# (docs/ctxnet-benchmark.md, "Why `ctxnet_ensemble` was the default of sessions 8-9"): the
# final networks train on all training windows for the median best epoch of the OCtx
# selection trainings (fixed cosine schedule, no early-stopping split), and three of them
# are averaged with the selection networks. The benchmark's CtxNet in sessions 8-9: better
# than ctxnet_dense in all five settings over all folds (contraction_intensity window CV
# error ratio 0.87); the CtxNet that fits the 30-minute budget of a 10-subject
# contraction_intensity run (28.3 min).
#   python train.py model=ctxnet_ensemble data=contraction_intensity 'data.classes=[2,3,4,5,6,7]'
#   python evaluate.py model@networks.ctxnet=ctxnet_ensemble 'classifiers=[svl,ctxnet]' ...
defaults:
  - ctxnet_dense
  - _self_
final_epochs: selected
n_members: 3
