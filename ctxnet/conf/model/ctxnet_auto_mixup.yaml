# ctxnet_auto with the time-domain set trained with mixup (Beta(0.2, 0.2) shares, as
# ctxnet_inputs_mixup) as a third candidate that is entered only where the fit's splits
# hold out whole repetitions (validation: repetitions; ctxnet.models.inputs). Mixup helped
# every repetition-wise development setting and hurt 3DC's window CV, where the inner
# SqCov of neighbouring windows cannot see its harm (docs/ctxnet-benchmark.md): so under
# window CV every fit is exactly ctxnet_auto's (tested), and under cv=repetitions OCtx's
# inner validation chooses among the three candidates.
#   python evaluate.py model@networks.ctxnet=ctxnet_auto_mixup 'classifiers=[ctxnet]' 'methods=[octx]' protocol.cv=repetitions ...
defaults:
  - ctxnet_auto
  - /features@features.td_mixup.features: td
  - _self_
features:
  td_mixup:
    mixup: 0.2
    validation: repetitions
