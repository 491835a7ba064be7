# ctxnet_td with LOSO pretraining chosen in every fit by OCtx's inner validation: two
# candidates, the time-domain set from random weights (td) and the same set from the
# encoder pretrained on the other subjects (td_loso, filled in by pretrain=loso in
# evaluate.py; train.py pretrains one input set: use ctxnet_td there). Twice the selection
# trainings of ctxnet_td, as ctxnet_inputs; OCtx only.
#   python evaluate.py model@networks.ctxnet=ctxnet_loso pretrain=loso 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet
  - /features@features.td: td
  - /features@features.td_loso.features: td
  - _self_
features:
  td_loso:
    pretrained_encoder: loso
dense_step: 100          # as conf/model/ctxnet_dense.yaml
final_epochs: selected   # as conf/model/ctxnet_ensemble.yaml
n_members: 3
