# ctxnet_inputs with a compact MLP (two hidden layers of 128,
# conf/encoder/mlp_compact.yaml) trained on batches of 128: 0.55-0.65x the fit. Session 11
# (docs/ctxnet-benchmark.md, "A compact CtxNet for the budget"): the 10-subject
# contraction_intensity run takes 25.8 min, inside the 30-minute budget; repetition-wise
# it is level-to-better than ctxnet_inputs (error ratios 0.89 vs 0.90 on
# contraction_intensity, 0.77 vs 0.79 on 3DC), but it loses the window-CV gain (1.03 vs
# 0.50, 0.84 vs 0.73) and falls just below SVL on the synthetic demo: an option, not the
# default. An encoder named on the command line still wins:
#   python evaluate.py model@networks.ctxnet=ctxnet_compact 'classifiers=[ctxnet]' 'methods=[octx]' ...
#   python train.py model=ctxnet_compact encoder=cnn1d ...   (the compact MLP replaced)
defaults:
  - ctxnet_inputs
  # The encoder group is a sibling of this one (`encoder` at the top of train.yaml and
  # evaluate.yaml, listed before `model` there so that this override can change it).
  - override /encoder@_global_.encoder: mlp_compact
  - _self_
batch_size: 128
