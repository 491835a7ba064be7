# ctxnet_inputs with a third candidate input set: the time-domain set trained with mixup
# (Beta(0.2, 0.2) shares; model.mixup). OCtx's inner validation chooses among the three,
# as among the two of ctxnet_inputs (ctxnet.models.inputs): the inner folds follow the
# outer validation, so mixup, which helped across repetitions and hurt between
# neighbouring windows on the development subjects (docs/ctxnet-benchmark.md), is taken
# where the training part says so.
#   python evaluate.py model@networks.ctxnet=ctxnet_inputs_mixup 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet_inputs
  - /features@features.td_mixup.features: td
  - _self_
features:
  td_mixup:
    mixup: 0.2
