# 1-D CNN on raw windows: (B, T, C) -> (B, out_dim); input_kind windows. Own front end:
# per-window DC removal, RMS normalisation, strided stem; mean + log-energy pooling.
_target_: ctxnet.models.encoders.CNN1DEncoder
_partial_: true
channels: [32, 64, 64] # stem, then one stride-2 Conv1d -> BatchNorm -> GELU block each
kernel: 9
stem_stride: 4
rms_norm: true
dropout: 0.2
out_dim: 128
