# ctxnet_auto with a third input candidate, td_pattern: Hudgins' set beside the
# force-invariant spatial pattern (conf/features/td_pattern.yaml; session 29's proxy
# screen, docs/ctxnet-benchmark.md). The inner validation chooses among dwt_td, td and
# td_pattern fit by fit, under either validation.
#   python -m benchmarks.ctxnet --model ctxnet_auto_pattern --settings ci-reps ...
defaults:
  - ctxnet_auto
  - /features@features.td_pattern.features: td_pattern
  - _self_
