# The MLP on feature columns beside the 1-D CNN on the raw window (ctxnet.models.hybrid.
# HybridEncoder): (B, F + T*C) -> (B, 256 + 128); input_kind features, the raw window the
# last T*C columns (ctxnet.features.RawWindow last in the extractor: model=ctxnet_hybrid).
# Its two parts take the arguments of conf/encoder/mlp.yaml and cnn1d.yaml (the same
# values here, tested); the window shape comes from the data.
_target_: ctxnet.models.hybrid.HybridEncoder
_partial_: true
features:              # MLPEncoder on the feature columns
  hidden: [256, 256]
  dropout: 0.2
  input_dropout: 0.1
  skip: false
window:                # CNN1DEncoder on the raw window
  channels: [32, 64, 64]
  kernel: 9
  stem_stride: 4
  rms_norm: true
  dropout: 0.2
  out_dim: 128
