# ctxnet_auto_pattern_td with the time-domain candidate (td) also entered only where the
# fit's splits hold out whole repetitions: under window CV CtxNet reads td_pattern alone
# (one candidate, half the selection trainings of the three of
# ctxnet_auto_pattern_windows), under repetition-wise CV the inner validation chooses
# between dwt_td and td, exactly ctxnet_auto's fits (tested). Why: time (session 31,
# docs/ctxnet-benchmark.md).
#   python -m benchmarks.ctxnet --model ctxnet_auto_pattern_only --settings ci-windows ...
defaults:
  - ctxnet_auto_pattern_td
  - _self_
features:
  td:
    validation: repetitions
