# MLP on DWT features: (B, F) -> (B, hidden[-1]); input_kind features (F = 192 for 8 channels).
name: mlp
params:
  hidden: [256, 256]     # Linear -> LayerNorm -> GELU -> Dropout per entry
  dropout: 0.2
  input_dropout: 0.1     # dropout on the input features
