# ctxnet_auto with the channel-wise encoder (conf/encoder/channelwise.yaml; README Next:
# "a channel-independent encoder"): every electrode's feature columns go through one
# shared MLP, the electrode embeddings side by side then through the MLP of
# conf/encoder/mlp.yaml before the box heads. Everything else is ctxnet_auto's (tested):
# the same candidate input sets, the inner-validation choice, dense windows, the
# fixed-schedule final members. Session 26 measured it on the development subjects
# (docs/ctxnet-benchmark.md, "Session 26").
#   python evaluate.py model@networks.ctxnet=ctxnet_channelwise 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet_auto
  - override /encoder@_global_.encoder: channelwise
  - _self_
