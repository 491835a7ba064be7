# Signalset 3 (Al-Timemy, Khushaba et al. 2016) in its original .mat layout:
# <root>/A1_Force Exp/Th_low/A1_Th_low_t1.mat ... (data.root required).
_target_: ctxnet.data.Signalset3
root: ${oc.env:CTXNET_SIGNALSET3,???}
forces: [low]              # low | med | high
window_ms: 500
# Selection and windowing (the same keys for every source; see ctxnet.data.source.Source).
subjects: ${oc.select:subjects,null}   # top-level `subjects=[...]` selects subjects
classes: null        # names or source codes; the i-th selected class becomes class i
n_channels: 8        # keep the first k channels
step_ms: null        # default: non-overlapping windows
nonfinite: error     # error | drop (windows with NaN/inf) | zero
