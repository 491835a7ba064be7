# @package _global_
# Tune CtxNet for your own data with Optuna (pip install ctxnet[optuna]), as in
# lightning-hydra-template: every trial is one train.py job, whose return value (the mean
# held-out SqCov of the selected subjects, see conf/train.yaml) Optuna maximises. Tune on
# development subjects, never on the subjects and folds you report:
#   python train.py -m hparams_search=ctxnet_optuna data=contraction_intensity \
#       'data.classes=[2,3,4,5,6,7]' subjects=[S1,S2] hydra.sweeper.n_trials=30
# Then put the best values (multirun/.../optimization_results.yaml) into your config and run
# evaluate.py on the other subjects.
defaults:
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe

hydra:
  mode: MULTIRUN
  sweeper:
    direction: maximize
    study_name: ctxnet
    storage: null          # in memory; e.g. sqlite:///ctxnet.db to share or resume a study
    n_trials: 20
    n_jobs: 1              # trials in parallel
    sampler:
      seed: ${seed}
      n_startup_trials: 5  # random trials before the TPE model takes over
    # The search space: learning rate, weight decay, the MLP's dropout and input dropout,
    # the ensemble size and the epoch count.
    params:
      model.lr: tag(log, interval(0.0003, 0.01))
      model.weight_decay: tag(log, interval(0.0001, 0.1))
      encoder.dropout: interval(0.0, 0.5)
      encoder.input_dropout: interval(0.0, 0.3)
      model.n_members: choice(1, 3)
      trainer.max_epochs: choice(60, 100, 150)  # integer settings: choice or int(interval(...));
                                                # a float such as 87.3 is refused, not truncated
      # Tuning for repetition-wise use (protocol.cv=repetitions), add the early-stopping
      # split and metric, which act only there: model.val_split: choice(repetitions, auto)
      # and model.monitor: choice(val_loss, auto) (docs/ctxnet-benchmark.md, "Session 21").
