# One MLP shared by every electrode's feature columns, then an MLP across the electrodes
# (ctxnet.models.channelwise.ChannelwiseEncoder): (B, F) -> (B, hidden[-1]); input_kind
# features, computed inside CtxNet electrode by electrode (model.features: td, dwt_td...),
# the electrode of each column found from the extractor. model=ctxnet_channelwise.
_target_: ctxnet.models.channelwise.ChannelwiseEncoder
_partial_: true
channel_hidden: [32]   # the shared per-electrode MLP (Linear -> LayerNorm -> GELU -> Dropout)
hidden: [256, 256]     # the MLP across the electrode embeddings (conf/encoder/mlp.yaml's)
dropout: 0.2
input_dropout: 0.1     # dropout on the input features
