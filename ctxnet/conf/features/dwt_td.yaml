# The paper's DWT set and Hudgins' time-domain set side by side (sklearn FeatureUnion):
# 192 + 32 = 224 columns for 8 channels (conf/features/dwt.yaml, conf/features/td.yaml).
_target_: sklearn.pipeline.FeatureUnion
_convert_: all
transformer_list:
  - - dwt
    - _target_: ctxnet.features.DWTFeatures
      wavelet: db6
      level: 3
      ar_order: 3
      ar_intercept: true
  - - td
    - _target_: ctxnet.features.TimeDomainFeatures
      threshold: 0.0
