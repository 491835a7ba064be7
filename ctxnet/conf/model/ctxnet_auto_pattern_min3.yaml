# ctxnet_auto_pattern_only with the DWT + time-domain candidate (dwt_td) entered only where
# every OCtx inner fold trains on at least three whole repetitions (min_repetitions: 3,
# ctxnet.models.inputs): there the inner validation chooses between dwt_td and td as in
# ctxnet_auto_pattern_only; where an inner fold trains on two (contraction_intensity
# repetition-wise: three training repetitions per outer fold) CtxNet reads the time-domain
# set alone. Why: with two repetitions the inner SqCov does not tell the two sets apart
# (correlation with the test difference -0.06 over session 34's development fits, 0.53 on
# 3DC), so the choice was a coin flip at twice the selection trainings. Under window CV,
# and wherever the inner folds hold three or more repetitions (every 3DC fit), the fits
# are exactly ctxnet_auto_pattern_only's (tested). The benchmark's default since session 35
# (a speed lever under the development rule; docs/ctxnet-benchmark.md).
#   python -m benchmarks.ctxnet --model ctxnet_auto_pattern_min3 --settings ci-reps ...
defaults:
  - ctxnet_auto_pattern_only
  - _self_
features:
  dwt_td:
    min_repetitions: 3
