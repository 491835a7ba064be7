# Contraction Intensity (Scheme & Englehart 2013), LibEMG's public copy: 10 subjects,
# 7 classes (C1 No Movement .. C7 Hand Open), 8 channels, 1000 Hz, 4 repetitions.
# data.classes=[2,3,4,5,6,7] keeps the six active classes.
_target_: ctxnet.data.ContractionIntensity
root: ${oc.env:CTXNET_CONTRACTION_INTENSITY,../shared/data/contraction_intensity}
forces: [Light, Medium, Hard]
window_ms: 500
# Selection and windowing (the same keys for every source; see ctxnet.data.source.Source).
subjects: ${oc.select:subjects,null}   # top-level `subjects=[...]` selects subjects
classes: null        # names or source codes; the i-th selected class becomes class i
n_channels: 8        # keep the first k channels
step_ms: null        # default: non-overlapping windows
nonfinite: error     # error | drop (windows with NaN/inf) | zero
