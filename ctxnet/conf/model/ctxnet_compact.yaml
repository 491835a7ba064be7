# ctxnet_inputs with a compact MLP (two hidden layers of 128, conf/encoder/mlp_compact.yaml)
# trained on batches of 128: about 0.55x the fit time, chosen in session 11 on the
# development subjects (contraction_intensity S1, S2; 3DC P1, P2) to bring the 10-subject
# contraction_intensity run inside the 30-minute budget (README, "CtxNet against the best
# scikit-learn recognizer"). An encoder named on the command line still wins:
#   python evaluate.py model@networks.ctxnet=ctxnet_compact 'classifiers=[ctxnet]' 'methods=[octx]' ...
#   python train.py model=ctxnet_compact encoder=cnn1d ...   (the compact MLP replaced)
defaults:
  - ctxnet_inputs
  # The encoder group is a sibling of this one (`encoder` at the top of train.yaml and
  # evaluate.yaml, listed before `model` there so that this override can change it).
  - override /encoder@_global_.encoder: mlp_compact
  - _self_
batch_size: 128
