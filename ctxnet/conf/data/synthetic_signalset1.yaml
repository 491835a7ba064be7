# Synthetic stand-in for the paper's signalset 1: one subject, 8 classes, 8 channels,
# 1000 Hz, 100 windows of 1000 ms per class (each measurement is one window).
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.SyntheticEMG
name: synthetic_signalset1
n_subjects: 1
class_names: [wrist flexion, wrist extension, ulnar deviation, radial deviation,
              index+middle flexion, index+middle extension, ring+little flexion,
              ring+little extension]
n_generated_channels: 8
sampling_rate: 1000
force_levels: [low]
n_trials: 100
trial_seconds: 1.0
n_muscles: 8
separation: 0.75
hard_subject: null
noise: 0.05
powerline: 0.0
seed: 1
forces: [low]
window_ms: 1000
