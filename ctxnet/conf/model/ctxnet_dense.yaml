# CtxNet with the training-data levers kept after the development study
# (docs/ctxnet-benchmark.md, "How the shipped configuration was chosen"): the DWT and
# time-domain features side by side, computed by CtxNet itself from raw windows, and dense
# training windows every 100 samples (100 ms at 1000 Hz). Everything else as
# conf/model/ctxnet.yaml.
#   python train.py model=ctxnet_dense data=contraction_intensity 'data.classes=[2,3,4,5,6,7]'
#   python evaluate.py model@networks.ctxnet=ctxnet_dense 'classifiers=[svl,ctxnet]' ...
defaults:
  - ctxnet
  - /features@features: dwt_td
  - _self_
dense_step: 100
