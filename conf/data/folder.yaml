# Your own recordings: <root>/dataset.yaml and <root>/<subject>/<class>/<trial>.npy|.csv.
_target_: ctxnet.data.FolderDataset
root: ???
forces: null
window_ms: 500
# Selection and windowing (the same keys for every source; see ctxnet.data.source.Source).
subjects: ${oc.select:subjects,null}   # top-level `subjects=[...]` selects subjects
classes: null        # names or source codes; the i-th selected class becomes class i
n_channels: 8        # keep the first k channels
step_ms: null        # default: non-overlapping windows
nonfinite: error     # error | drop (windows with NaN/inf) | zero
