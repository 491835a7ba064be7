# Synthetic stand-in for the paper's signalset 2: one amputee, 5 grips, 8 channels,
# 1000 Hz, 60 windows of 1000 ms per class.
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.SyntheticEMG
name: synthetic_signalset2
n_subjects: 1
class_names: [precision grip, lateral grip, hook grip, spherical grip, cylindrical grip]
n_generated_channels: 8
sampling_rate: 1000
force_levels: [low]
n_trials: 60
trial_seconds: 1.0
n_muscles: 6
separation: 0.75
hard_subject: null
noise: 0.05
powerline: 0.0
seed: 2
forces: [low]
window_ms: 1000
