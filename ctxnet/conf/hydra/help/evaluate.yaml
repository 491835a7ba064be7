# python evaluate.py --help (conf/evaluate.yaml: `override hydra/help: evaluate`).
app_name: evaluate.py
template: |-
  evaluate.py: the paper's comparison, every subject x classifier x method (Plain, RCtx,
  OCtx) x outer fold, resumable; writes results.csv, tables.md/.tex (the paper's format),
  scores.png, ranks.png and structure.png into out_dir.

    python evaluate.py data=contraction_intensity 'data.classes=[2,3,4,5,6,7]' n_jobs=2
    python evaluate.py subjects=[A1,A2] 'classifiers=[svl,nb,ctxnet]' out_dir=outputs/mine
    python evaluate.py protocol.cv=repetitions      # repetition-wise instead of window CV

  == Main options ==
  subjects=[S1,S2]            the subjects (null: all)
  classifiers=[svl,svr,nb,nn,rf]   base classifiers; add ctxnet for CtxNet
  methods=[plain,rctx,octx]   numbered 1, 2, 3 in the tables
  n_jobs=1                    outer folds in parallel (results identical)
  correction=holm alpha=0.05  the statistics
  report_only=true            tables from out_dir's cells, no fitting
  out_dir=...                 resumes there (run.json guards it against other settings)
  networks.ctxnet.<key>=      CtxNet's settings (model@networks.ctxnet=ctxnet_ensemble)
  pretrain=loso               CtxNet's encoder pretrained per subject on the other subjects

  == Config groups it uses (group=option) ==
  data: authors_csv, contraction_intensity, folder, signalset3, synthetic, synthetic_signalset1, synthetic_signalset2, threedc
  structure: signalset1, signalset2, signalset3, twelve_class
  features: dwt, dwt_td, td, td_pattern, td_tdpsd, tdpsd
  model@networks.ctxnet: ctxnet, ctxnet_auto, ctxnet_auto_linear, ctxnet_auto_mixup, ctxnet_auto_partner, ctxnet_auto_pattern, ctxnet_auto_pattern_min3, ctxnet_auto_pattern_only, ctxnet_auto_pattern_td, ctxnet_auto_pattern_windows, ctxnet_auto_smooth, ctxnet_auto_sp, ctxnet_auto_split, ctxnet_channelwise, ctxnet_compact, ctxnet_dense, ctxnet_ensemble, ctxnet_hybrid, ctxnet_inputs, ctxnet_inputs_mixup, ctxnet_joint, ctxnet_linear, ctxnet_loso, ctxnet_td
  encoder: channelwise, cnn1d, hybrid, mlp, mlp_compact, tcn
  trainer: default, gpu
  pretrain: loso, none
  protocol: default

  Errors are one line (HYDRA_FULL_ERROR=1: the traceback). The composed config: --cfg job.
  Hydra's own flags: --hydra-help.
