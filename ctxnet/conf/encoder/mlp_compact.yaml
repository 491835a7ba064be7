# The MLP of conf/encoder/mlp.yaml at half the width: (B, F) -> (B, 128); the encoder of
# model=ctxnet_compact (conf/model/ctxnet_compact.yaml), tried there on the development
# subjects (docs/ctxnet-benchmark.md, "A compact CtxNet for the budget").
defaults:
  - mlp
  - _self_
hidden: [128, 128]     # Linear -> LayerNorm -> GELU -> Dropout per entry
