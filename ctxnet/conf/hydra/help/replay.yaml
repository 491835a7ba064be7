# python -m ctxnet.jobs.replay --help (conf/replay.yaml: `override hydra/help: replay`).
app_name: python -m ctxnet.jobs.replay
template: |-
  python -m ctxnet.jobs.replay: online control replayed on real recordings: the movement
  sequences performed as contractions separated by real rest, streamed through the
  controller fitted on the subject's other repetitions; writes replay.csv, events.csv,
  summary.csv/.md, thresholds.csv, timeline.png, structure.png (tradeoff.png with replay.sweep).

    python -m ctxnet.jobs.replay subjects=[S1,S2]
    python -m ctxnet.jobs.replay data=threedc classifier=nb replay.sweep=[1.5,2,3]

  == Main options ==
  subjects=[S1,S2]        the subjects (null: all)
  binding=random          random (RCtx) | optimised (OCtx)
  recognizer=...          null: ContextRecognizer over classifier; or a _target_ node
  replay.trials=[1]       held-out repetitions (null: each in turn)
  replay.calibration=     training | training_force | session
  replay.thresholds=      fixed | chosen
  replay.sweep=[...]      extra onset ratios -> tradeoff.png
  online.controller.<key>=, online.detector.<key>=   controller and detector settings

  == Config groups it uses (group=option) ==
  data: contraction_intensity, threedc
  structure: signalset1, signalset2, signalset3, twelve_class
  features: dwt, dwt_td, td, td_pattern, td_tdpsd, tdpsd
  classifier: nb, nn, rf, svl, svr
  online: default

  Errors are one line (HYDRA_FULL_ERROR=1: the traceback). The composed config: --cfg job.
  Hydra's own flags: --hydra-help.
