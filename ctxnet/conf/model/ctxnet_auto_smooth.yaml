# ctxnet_auto with the time-domain set trained with label smoothing (0.1 inside every box)
# as a third candidate that is entered only where the fit's splits hold out whole
# repetitions (validation: repetitions; ctxnet.models.inputs), as ctxnet_auto_mixup enters
# mixup. Label smoothing in every fit (session 23) raised the repetition-wise development
# settings and lowered window CV, so here OCtx's inner validation chooses it fit by fit
# under cv=repetitions and every window-CV fit is exactly ctxnet_auto's (tested). Under
# repetition-wise splits monitor: auto watches val_acc, which smoothing leaves unchanged.
#   python evaluate.py model@networks.ctxnet=ctxnet_auto_smooth 'classifiers=[ctxnet]' 'methods=[octx]' protocol.cv=repetitions ...
defaults:
  - ctxnet_auto
  - /features@features.td_smooth.features: td
  - _self_
features:
  td_smooth:
    label_smoothing: 0.1
    validation: repetitions
