# Hudgins' time-domain set and the force-invariant spatial pattern side by side (sklearn
# FeatureUnion): 32 + 16 = 48 columns for 8 channels (conf/features/td.yaml;
# ctxnet.features.SpatialPattern: log MAV and log WL of each channel less their mean over
# the channels). Session 29's proxy screen: docs/ctxnet-benchmark.md.
_target_: sklearn.pipeline.FeatureUnion
_convert_: all
transformer_list:
  - - td
    - _target_: ctxnet.features.TimeDomainFeatures
      threshold: 0.0
  - - pattern
    - _target_: ctxnet.features.SpatialPattern
      floor: 1.0e-12
