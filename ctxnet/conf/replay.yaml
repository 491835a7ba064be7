# python -m ctxnet.jobs.replay [data=threedc] [subjects=[S1,S2]] [classifier=nb]
#                              [online.controller.reject_below=0.5] [replay.sweep=[1.5,2,3]]
# Streams built from real recordings: the protocol's movement sequences performed as
# contractions of the bound classes, separated by real rest; the controller of each
# held-out repetition (recognizer, calibration, thresholds, rest veto) comes from the
# subject's other repetitions only.
defaults:
  - data: contraction_intensity
  - structure: signalset3
  - features: dwt
  - classifier: svl
  - online: default
  - replay_data@_global_: ${data}   # the dataset's active classes and rest class
  - _self_
  - override hydra/help: replay           # --help: what it does, main options, its groups
  - override hydra/job_logging: stdout   # no empty <job>.log files (nothing logs there)

subjects: null         # null: every subject of the dataset
binding: random        # random (RCtx, drawn with seed) | optimised (OCtx)
recognizer: null       # null: ContextRecognizer over `classifier`; or any recognizer with
                       # the box state machine, given structure/binding/random_state, e.g.
                       # recognizer={_target_:ctxnet.models.CtxNetClassifier,encoder:mlp}
seed: 0

replay:
  trials: null         # held-out repetitions (null: each in turn)
  forces: null         # force levels streamed (null: data.forces)
  sequences: null      # indices of the movement sequences (null: all)
  calibration: training  # training: on the rest recordings of the training repetitions;
                       # training_force: the same, of the streamed force only;
                       # session: on the first calibration_s of the held-out repetition's
                       # rest at that force (the streamed rest is then the remainder)
  calibration_s: 1.0   # length of the session calibration
  thresholds: fixed    # chosen: per subject and held-out repetition, the least sensitive
                       # onset ratio that detects `sensitivity` of the training
                       # contractions of every force (ctxnet.online.thresholds);
                       # fixed: online.detector.on_ratio / off_ratio
  ratios: [1.3, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0]  # candidate onset ratios (x rest level)
  sensitivity: 0.98    # fraction of training contractions per force the ratio must detect
  veto: true           # rest veto: a rest-vs-active model fitted on the training rest
  veto_threshold: 0.5  # segment vetoed when its mean probability of rest reaches this
  sweep: null          # extra fixed onset ratios streamed for the trade-off (tradeoff.png)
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
