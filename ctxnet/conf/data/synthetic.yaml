# The embedded default: a synthetic stand-in for the paper's signalset 3 (no files needed).
# 9 subjects (A9 clearly harder), 6 classes with the paper's names, 8 channels, 2000 Hz.
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.SyntheticEMG
name: synthetic
n_subjects: 9
class_names: null          # default: the six signalset-3 classes
n_generated_channels: 8
sampling_rate: 2000
force_levels: [low, med, high]
n_trials: 5
trial_seconds: 8.0
n_muscles: 6
separation: 0.75
hard_subject: 9
noise: 0.05
powerline: 0.0             # relative amplitude of 50 Hz interference (0: off)
seed: 0
forces: [low]              # the paper evaluates the low force level
window_ms: 500
