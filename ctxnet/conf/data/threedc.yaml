# The 3DC dataset (Cote-Allard et al. 2019) in its public repository's layout:
# <root>/Participant<p>/{train,test}/EMG/3dc_EMG_gesture_<rep>_<class>.txt, 10 channels,
# 1000 Hz, 11 classes (0 no motion .. 10 pinch grip), 8 repetitions of about 5 s
# (train 0-3 -> repetitions 1-4, test 0-3 -> 5-8). data.classes=[2,4,6,5,9,8] keeps the
# six active classes that contraction_intensity also has, in its order.
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.ThreeDC
root: ${oc.env:CTXNET_3DC,../shared/data/3dc}
forces: null
window_ms: 500
n_channels: 10       # all 10 bipolar channels
