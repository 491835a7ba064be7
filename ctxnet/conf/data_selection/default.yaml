# Selection and windowing: the same keys for every data source (ctxnet.data.source.Source),
# included by every conf/data/*.yaml, which may override any of them after it.
subjects: ${oc.select:subjects,null}   # top-level `subjects=[...]` selects subjects
classes: null        # names or source codes; the i-th selected class becomes class i
n_channels: 8        # keep the first k channels
step_ms: null        # default: non-overlapping windows
nonfinite: error     # error | drop (windows with NaN/inf) | zero
