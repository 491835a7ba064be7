# python train.py --help (conf/train.yaml: `override hydra/help: train`).
app_name: train.py
template: |-
  train.py: train one model per subject on a stratified split and score the held-out part
  with the paper's sequence protocol (SqCov, ZO); writes <out_dir>/<subject>/{model.ckpt or
  model.joblib, metrics.json, metrics.csv, curve.png} and <out_dir>/metrics.csv
  (out_dir=... moves them; hydra.run.dir only Hydra's .hydra/ record).

    python train.py model=ctxnet data=signalset3 data.root=/path/to/signalset3
    python train.py model=svl subjects=[A1] out_dir=outputs/svl
    python train.py -m encoder=mlp,cnn1d,tcn                   # a local sweep
    python train.py -m hparams_search=ctxnet_optuna data=contraction_intensity 'data.classes=[2,3,4,5,6,7]' subjects=[S1,S2]

  == Main options ==
  subjects=[S1,S2]     the subjects (null: all)
  method=octx          plain | rctx | octx (no binding, RCtx's random one, optimised)
  test_fraction=0.2    held-out share of every class
  seed=0               splits, draws, bindings, every model
  out_dir=...          where the results go (run.json guards it against other settings)
  trainer.max_epochs=  and the other keys of the groups below, e.g. model.lr=0.001

  == Config groups it uses (group=option) ==
  data: authors_csv, contraction_intensity, folder, signalset3, synthetic, synthetic_signalset1, synthetic_signalset2, threedc
  structure: signalset1, signalset2, signalset3, twelve_class
  features: dwt, dwt_td, td, td_pattern, td_tdpsd, tdpsd
  model: ctxnet, ctxnet_auto, ctxnet_auto_linear, ctxnet_auto_mixup, ctxnet_auto_partner, ctxnet_auto_pattern, ctxnet_auto_pattern_min3, ctxnet_auto_pattern_only, ctxnet_auto_pattern_td, ctxnet_auto_pattern_windows, ctxnet_auto_smooth, ctxnet_auto_sp, ctxnet_auto_split, ctxnet_channelwise, ctxnet_compact, ctxnet_dense, ctxnet_ensemble, ctxnet_hybrid, ctxnet_inputs, ctxnet_inputs_mixup, ctxnet_joint, ctxnet_linear, ctxnet_loso, ctxnet_td, nb, nn, rf, svl, svr
  encoder: channelwise, cnn1d, hybrid, mlp, mlp_compact, tcn
  trainer: default, gpu
  pretrain: loso, none
  protocol: default
  hparams_search: ctxnet_optuna

  Errors are one line (HYDRA_FULL_ERROR=1: the traceback). The composed config: --cfg job.
  Hydra's own flags: --hydra-help.
