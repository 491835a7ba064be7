# ctxnet_auto with td_pattern (Hudgins' set beside the force-invariant spatial pattern,
# conf/features/td_pattern.yaml) as a third input candidate under window CV only
# (validation: windows, ctxnet.models.inputs): its repetition-wise fits are exactly
# ctxnet_auto's. Why only there: as a candidate under both validations
# (ctxnet_auto_pattern) the inner validation chose it in 19 of 28 repetition-wise fits
# and the outer SqCov fell on both datasets (session 29), while under window CV the
# scikit-learn recognizers on td_pattern are the best in every setting (session 30:
# docs/ctxnet-benchmark.md).
#   python -m benchmarks.ctxnet --model ctxnet_auto_pattern_windows --settings ci-windows ...
defaults:
  - ctxnet_auto
  - /features@features.td_pattern.features: td_pattern
  - _self_
features:
  td_pattern:
    validation: windows
