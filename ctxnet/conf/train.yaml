# python train.py [model=ctxnet|svl|svr|nb|nn|rf] [encoder=mlp|cnn1d|tcn|hybrid|channelwise] [pretrain=none|loso]
#                 [data=synthetic|contraction_intensity|...] [subjects=[S1]] [trainer.max_epochs=..]
# Per subject: a stratified held-out split, fit on the rest, SqCov/ZO of the paper's sequence
# protocol on the held-out split; writes <out_dir>/<subject>/{model.ckpt|model.joblib,
# metrics.json, metrics.csv, curve.png} and <out_dir>/metrics.csv.
# Sweeps: python train.py -m encoder=mlp,cnn1d,tcn (joblib, local) or add
# hydra/launcher=submitit_slurm (SLURM; see conf/hydra/launcher/submitit_slurm.yaml);
# tuning: python train.py -m hparams_search=ctxnet_optuna subjects=[...] (development subjects).
defaults:
  - data: synthetic
  - structure: signalset3
  - features: dwt
  - encoder: mlp          # before model: a model option may override it (ctxnet_compact)
  - model: ctxnet
  - trainer: default
  - pretrain: none
  - protocol: default
  - _self_
  - hparams_search: null    # hparams_search=ctxnet_optuna: an Optuna search (conf/hparams_search/)
  - override hydra/launcher: joblib
  - override hydra/help: train           # --help: what it does, main options, its groups
  - override hydra/job_logging: stdout   # no empty <job>.log files (nothing logs there)

subjects: null          # e.g. [S1,S2] or [1,2]; null = all
method: octx            # plain | rctx | octx (the binding: none, RCtx's random one, optimised)
seed: 0
test_fraction: 0.2      # stratified held-out share of every subject's windows
out_dir: outputs/train/${hydra:runtime.choices.data}-${hydra:runtime.choices.model}

# The sequence protocol (conf/protocol/) chooses OCtx's binding and scores the held-out
# split (its n_folds is not used here; reuse only changes the speed of scikit-learn fits).


hydra:
  run:
    dir: ${out_dir}
  sweep:
    # In a sweep every job writes into its own folder <dir>/<job number> (its overrides
    # are in .hydra/overrides.yaml there); an explicit out_dir=... is used as given.
    # Local jobs run in parallel with joblib: hydra.launcher.n_jobs=... (default: all cores).
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
