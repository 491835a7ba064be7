# Signalset 3 (Al-Timemy, Khushaba et al. 2016) in its original .mat layout:
# <root>/A1_Force Exp/Th_low/A1_Th_low_t1.mat ... (data.root required).
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.Signalset3
root: ${oc.env:CTXNET_SIGNALSET3,null}
forces: [low]              # low | med | high
window_ms: 500
