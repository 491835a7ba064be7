# ctxnet_auto_pattern_windows with the DWT + time-domain candidate (dwt_td) entered only
# where the fit's splits hold out whole repetitions (validation: repetitions,
# ctxnet.models.inputs): under window CV the inner validation chooses between the
# time-domain set and td_pattern, under repetition-wise CV between dwt_td and td, exactly
# ctxnet_auto's fits (tested). Why: time. dwt_td is the costliest candidate (the DWT of
# every dense training window, 232 columns against 40 and 56), and the 10-subject
# contraction_intensity window-CV run of ctxnet_auto_pattern_windows is over the issue's
# 30 minutes on a 2-core VM (session 31; docs/ctxnet-benchmark.md). The candidates are
# listed here, not inherited from ctxnet_inputs, because a Hydra default places dwt_td there
# as a bare extractor, which cannot take a validation key; here each is {features: ...},
# so that an option on top may enter any of them under one validation only
# (ctxnet_auto_pattern_only). The other settings are ctxnet_auto's (tested).
#   python -m benchmarks.ctxnet --model ctxnet_auto_pattern_td --settings ci-windows ...
defaults:
  - ctxnet
  - /features@features.dwt_td.features: dwt_td
  - /features@features.td.features: td
  - /features@features.td_pattern.features: td_pattern
  - _self_
features:
  dwt_td:
    validation: repetitions
  td_pattern:
    validation: windows
dense_step: 100          # the rest as conf/model/ctxnet_auto.yaml
final_epochs: selected
n_members: 3
monitor: auto
