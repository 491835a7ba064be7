# python -m ctxnet.online.replay [subjects=[S1,S2]] [classifier=nb] [online.reject_below=0.5]
# Streams built from real recordings: the protocol's movement sequences performed as
# contractions of the bound classes, separated by real rest; the recognizer of each
# held-out repetition is fitted on the subject's other repetitions.
defaults:
  - data: contraction_intensity
  - structure: signalset3
  - features: dwt
  - classifier: svl
  - online: default
  - _self_

data:
  classes: [2, 3, 4, 5, 6, 7]   # the recognizer's classes (the structure's C = 6)
rest_class: 1                   # source code of the rest class (No Movement), for rest only

subjects: [S1, S2]     # null: all
binding: random        # random (RCtx, drawn with seed) | optimised (OCtx)
recognizer: null       # null: ContextRecognizer over `classifier`; or any recognizer with
                       # the box state machine, given structure/binding/random_state, e.g.
                       # recognizer={_target_:ctxnet.models.CtxNetClassifier,encoder:mlp}
seed: 0

replay:
  trials: null         # held-out repetitions (null: each in turn)
  forces: null         # force levels streamed (null: data.forces)
  sequences: null      # indices of the movement sequences (null: all)
  calibration: session # session: on the start of the held-out repetition's rest at that
                       # force (rest streamed from the remainder); training: on the rest
                       # recordings of the training repetitions
  calibration_s: 1.0   # length of the session calibration
  rest_s: 1.5          # rest before and after every contraction
  chunk_ms: 20.0       # acquisition block fed to the controller
  max_attempts: 2      # attempts at a contraction the prosthesis did not act on
  retry_shift_s: 0.75  # a retry streams the same recording from this much later
  timeline:            # the replay timeline.png shows (null: the first; sequence: the longest)
    subject: null
    trial: null
    force: null
    sequence: null

out_dir: outputs/replay/${hydra:runtime.choices.data}-${hydra:runtime.choices.structure}-${hydra:runtime.choices.classifier}

hydra:
  run:
    dir: ${out_dir}
  sweep:
    dir: multirun/replay
  job:
    chdir: false
