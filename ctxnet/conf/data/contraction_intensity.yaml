# Contraction Intensity (Scheme & Englehart 2013), LibEMG's public copy: 10 subjects,
# 7 classes (C1 No Movement .. C7 Hand Open), 8 channels, 1000 Hz, 4 repetitions.
# data.classes=[2,3,4,5,6,7] keeps the six active classes.
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.ContractionIntensity
root: ${oc.env:CTXNET_CONTRACTION_INTENSITY,../shared/data/contraction_intensity}
forces: [Light, Medium, Hard]
window_ms: 500
