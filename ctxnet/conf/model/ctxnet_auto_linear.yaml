# ctxnet_auto with a third input candidate, td_linear: the time-domain set through the MLP
# encoder without hidden layers, so that every box head is a multinomial logistic
# regression of the log-scaled, standardised features (the linear SVM's kind of model),
# entered under repetition-wise validation only (validation: repetitions: under window CV
# the fits are exactly ctxnet_auto's). The inner validation chooses among dwt_td, td and
# td_linear fit by fit. Session 19's linear candidate (ctxnet_linear) was measured before
# monitor: auto, when early stopping on a held-out repetition's loss kept the linear
# networks at their first epochs; session 28 measured this one (README, docs/ctxnet-benchmark.md).
#   python -m benchmarks.ctxnet --model ctxnet_auto_linear --settings ci-reps ...
defaults:
  - ctxnet_auto
  - /features@features.td_linear.features: td
  - _self_
features:
  td_linear:
    encoder_params:
      hidden: []
    validation: repetitions
