# Data + feature summary (python -m ctxnet.jobs.summary): the quickest check of a dataset.
defaults:
  - data: synthetic
  - features: dwt
  - override hydra/help: summary           # --help: what it does, main options, its groups
  - override hydra/job_logging: stdout
  - _self_

subjects: null

hydra:
  output_subdir: null
  run:
    dir: .
