# The paper authors' windowed CSV format: <root>/<class>/<k>.csv (';', decimal comma),
# sample_rate.txt, rejected/ excluded. Each file is one window.
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.AuthorsCSV
root: ${oc.env:CTXNET_AUTHORS_CSV,null}
subject: null              # default: the folder name
forces: null
window_ms: null            # one window per file
n_channels: null     # keep all channels (the public sample has 4)
