# ctxnet_auto_pattern_only with a linear partner under repetition-wise validation: the
# DWT + time-domain set through the MLP encoder without hidden layers (every box head a
# multinomial logistic regression of the standardised features, the linear SVM's kind of
# model), never chosen, its selection networks joined to every final ensemble
# (partner: true, ctxnet.models.inputs). Why: repetition-wise, CtxNet and the linear SVM
# are ahead on different subjects (README), and session 28's linear candidate, which
# replaced the MLPs where it won, lost. dwt_td because a linear model weighs more columns
# without the MLP's overfitting, and it holds the time-domain set. Under window CV the fits
# are exactly ctxnet_auto_pattern_only's (tested). Session 35 (docs/ctxnet-benchmark.md).
#   python -m benchmarks.ctxnet --model ctxnet_auto_partner --settings ci-reps ...
defaults:
  - ctxnet_auto_pattern_only
  - /features@features.linear.features: dwt_td
  - _self_
features:
  linear:
    encoder_params:
      hidden: []
    validation: repetitions
    partner: true
