# Your own recordings: <root>/dataset.yaml and <root>/<subject>/<class>/<trial>.npy|.csv.
defaults:
  - /data_selection@_here_: default   # subjects, classes, n_channels, step_ms, nonfinite
  - _self_

_target_: ctxnet.data.FolderDataset
root: null            # required: the folder holding dataset.yaml
forces: null
window_ms: 500
