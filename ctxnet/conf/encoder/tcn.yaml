# Temporal convolutional network on raw windows: (B, T, C) -> (B, out_dim); input_kind
# windows. Same front end as cnn1d, then residual blocks with dilations 1, 2, 4, ...
_target_: ctxnet.models.encoders.TCNEncoder
_partial_: true
width: 48
levels: 4              # residual blocks (dilations 1 .. 2^(levels-1))
kernel: 3
stem_stride: 8
rms_norm: true
dropout: 0.2
out_dim: 128
