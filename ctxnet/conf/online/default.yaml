# The online controller (ctxnet.online.Controller): one decision per detected contraction.
# Typed by a structured config (ctxnet.jobs.schemas): a wrong type fails at composition.
defaults:
  - schema
  - _self_

controller:
  window_ms: ${data.window_ms}   # windowing of a segment, as offline
  step_ms: ${data.step_ms}       # null: non-overlapping
  combine: mean        # mean | vote: how a segment's window scores make one decision
  score: auto          # auto | decision | proba | predict (see ctxnet.online.scoring)
  temperature: 1.0     # softmax temperature of decision scores -> confidence
  reject_below: 0.0    # confidence below this: "rejected", no state change (0: never)
  fold_linear: false   # svl: score each box by one folded matrix product (same decisions)
  threads: 1           # torch threads while deciding (null: leave as they are)
detector:              # envelope and onset/offset detection (ctxnet.online.detector)
  highpass_hz: 20.0    # per-channel high-pass before rectification
  envelope_hz: 5.0     # low-pass of the rectified, rest-normalised channels
  channels: max        # max | mean: how the channels make one envelope
  on_ratio: 2.0        # onset threshold: on_ratio x the rest envelope's mean
  off_ratio: 1.5       # offset threshold (hysteresis: off_ratio < on_ratio)
  min_on_ms: 50.0      # the envelope stays above the onset threshold this long
  min_off_ms: 100.0    # ... and below the offset threshold this long
  timeout_s: 1.5       # the paper's T: longest segment recorded for one decision
  refractory_ms: 0.0   # onsets ignored this long after each decision (movement time)
  settle_ms: 250.0     # start of each rest recording (and stream) left out of the calibration
  adapt_s: 0.0         # adaptive rest level: running minimum over this long (0: off)
  adapt_limit: 3.0     # ... within [1/3, 3] x the calibration level
