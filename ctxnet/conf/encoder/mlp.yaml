# MLP on DWT features: (B, F) -> (B, hidden[-1]); input_kind features (F = 192 for 8 channels).
# Any nn.Module class taking the object shape first (and with an input_kind attribute)
# can stand here as _target_ (a partial: CtxNet builds it for every training).
_target_: ctxnet.models.encoders.MLPEncoder
_partial_: true
hidden: [256, 256]     # Linear -> LayerNorm -> GELU -> Dropout per entry
dropout: 0.2
input_dropout: 0.1     # dropout on the input features
skip: false            # wide and deep: the input features beside the last hidden layer
