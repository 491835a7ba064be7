# python evaluate.py data=contraction_intensity structure=signalset3 data.classes=[2,3,4,5,6,7]
# Every selected subject x base classifier x method x outer fold (the paper's protocol).
defaults:
  - data: synthetic
  - structure: signalset3
  - features: dwt
  - encoder: mlp                    # CtxNet's encoder (conf/encoder/) (before model: a model option may override it)
  - model@networks.ctxnet: ctxnet   # CtxNet, used when `ctxnet` is in classifiers
  - trainer: default                # CtxNet's Lightning Trainer (conf/trainer/)
  - pretrain: none                  # loso: CtxNet's encoder pretrained on the other subjects
  - protocol: default               # the paper's protocol (conf/protocol/default.yaml)
  - _self_
  - override hydra/help: evaluate           # --help: what it does, main options, its groups
  - override hydra/job_logging: stdout   # no empty <job>.log files (nothing logs there)

seed: 0                             # folds, draws, RCtx's binding and every model
subjects: null                       # e.g. [S1,S2] or [1,2]; null = all
classifiers: [svl, svr, nb, nn, rf]  # the paper's base classifiers; add ctxnet for CtxNet
methods: [plain, rctx, octx]         # numbered 1, 2, 3 in the tables
n_jobs: 1                            # outer folds in parallel (results identical)
correction: holm                     # FWER correction (statsmodels name): holm, hommel, ...
alpha: 0.05
report_only: false                   # true: build results.csv/tables/plots from out_dir's cells
out_dir: outputs/evaluate/${hydra:runtime.choices.data}-${hydra:runtime.choices.structure}-${protocol.cv}


hydra:
  run:
    dir: ${out_dir}
  sweep:
    # Sharded runs (-m subjects=[S1],[S2],...) all write their cells into the one out_dir;
    # each job's own log goes here. Then: python evaluate.py ... report_only=true
    dir: multirun/evaluate/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
