# python -m ctxnet.jobs.summary --help (conf/summary.yaml: `override hydra/help: summary`).
app_name: python -m ctxnet.jobs.summary
template: |-
  python -m ctxnet.jobs.summary: the quickest check of a dataset: per subject the windows
  per class, window and feature shapes and the feature throughput, printed (nothing written).

    python -m ctxnet.jobs.summary data=contraction_intensity data.root=/path/to/it
    python -m ctxnet.jobs.summary data=folder data.root=/path/to/mine features=td

  == Main options ==
  subjects=[S1,S2]     the subjects (null: all)
  data.<key>=          e.g. data.classes=[2,3,4,5,6,7], data.step_ms=100

  == Config groups it uses (group=option) ==
  data: authors_csv, contraction_intensity, folder, signalset3, synthetic, synthetic_signalset1, synthetic_signalset2, threedc
  features: dwt, dwt_td, td, td_pattern, td_tdpsd, tdpsd

  Errors are one line (HYDRA_FULL_ERROR=1: the traceback). The composed config: --cfg job.
  Hydra's own flags: --hydra-help.
