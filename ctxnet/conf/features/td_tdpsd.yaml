# Hudgins' time-domain set and Khushaba's TD-PSD side by side (sklearn FeatureUnion):
# 32 + 48 = 80 columns for 8 channels (conf/features/td.yaml, conf/features/tdpsd.yaml).
_target_: sklearn.pipeline.FeatureUnion
_convert_: all
transformer_list:
  - - td
    - _target_: ctxnet.features.TimeDomainFeatures
      threshold: 0.0
  - - tdpsd
    - _target_: ctxnet.features.TDPSDFeatures
      power: 0.1
