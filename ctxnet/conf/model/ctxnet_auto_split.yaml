# ctxnet_auto with val_split: auto (ctxnet.models.training.early_stopping_split): under
# repetition-wise validation an early-stopping split holds out a whole repetition only
# where the training part holds at least three (one of them held out, two to train on); with
# fewer (contraction_intensity's inner training parts hold two of its four repetitions)
# it is a stratified split of windows, still watching val_acc. Session 20 found the
# window split better there and the held-out repetition better on 3DC (4-5 per inner
# training part). Under window CV every fit is exactly ctxnet_auto's (no groups).
#   python evaluate.py model@networks.ctxnet=ctxnet_auto_split 'classifiers=[ctxnet]' 'methods=[octx]' protocol.cv=repetitions ...
defaults:
  - ctxnet_auto
  - _self_
val_split: auto
