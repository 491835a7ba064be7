# The paper authors' windowed CSV format: <root>/<class>/<k>.csv (';', decimal comma),
# sample_rate.txt, rejected/ excluded. Each file is one window.
_target_: ctxnet.data.AuthorsCSV
root: ${oc.env:CTXNET_AUTHORS_CSV,???}
subject: null              # default: the folder name
forces: null
window_ms: null            # one window per file
# Selection and windowing (the same keys for every source; see ctxnet.data.source.Source).
subjects: ${oc.select:subjects,null}   # top-level `subjects=[...]` selects subjects
classes: null        # names or source codes; the i-th selected class becomes class i
n_channels: null     # keep all channels (the public sample has 4)
step_ms: null        # default: non-overlapping windows
nonfinite: error     # error | drop (windows with NaN/inf) | zero
