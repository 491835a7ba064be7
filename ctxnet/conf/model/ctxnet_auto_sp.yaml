# ctxnet_auto with a third input candidate, td_sp: the time-domain set starting from the
# encoder pretrained on the other subjects (filled in by pretrain=loso, as ctxnet_loso's
# td_loso), shrunk and perturbed before the fine-tune (Ash & Adams 2020): every encoder
# parameter 0.5 x its pretrained value + 0.1 x its fresh initialisation. OCtx's inner
# validation chooses among dwt_td, td and td_sp fit by fit; 1.5x the selection trainings
# of ctxnet_auto, and one pretraining per subject. OCtx only, and pretrain=loso is needed:
#   python evaluate.py model@networks.ctxnet=ctxnet_auto_sp pretrain=loso 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet_auto
  - /features@features.td_sp.features: td
  - _self_
features:
  td_sp:
    pretrained_encoder: loso
    encoder_shrink: 0.5
    encoder_perturb: 0.1
