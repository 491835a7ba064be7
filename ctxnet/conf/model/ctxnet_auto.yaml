# ctxnet_inputs with monitor: auto (ctxnet.models.callbacks.resolved_monitor). Under
# repetition-wise validation every training's early-stopping split is a held-out
# repetition, where the loss can be lowest after a few epochs (2-14 in a
# contraction_intensity fit) while the accuracy still rises: val_loss stops the selection
# trainings early, and final_epochs: selected then trains the final networks that few
# epochs. auto watches val_acc there and val_loss where the split is one of windows, so
# under window CV every fit is exactly ctxnet_inputs' (tested). The benchmark's CtxNet
# since session 19: it passed the development rule in two stages (S1, S2, P1, P2; then S3,
# P3); over all folds its repetition-wise error ratios are 0.91 (contraction_intensity,
# ctxnet_inputs 0.90) and 0.80 (3DC, 0.86; README).
#   python evaluate.py model@networks.ctxnet=ctxnet_auto 'classifiers=[ctxnet]' 'methods=[octx]' protocol.cv=repetitions ...
defaults:
  - ctxnet_inputs
  - _self_
monitor: auto
