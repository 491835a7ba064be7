# CtxNet (ctxnet.models.CtxNetClassifier): shared encoder -> masked per-box heads, trained
# jointly. The encoder comes from conf/encoder/ (encoder=mlp|cnn1d|tcn|hybrid|channelwise|
# mlp_compact), max_epochs and the other Lightning Trainer arguments from conf/trainer/;
# the binding from the method
# (plain | rctx | octx) of train.py or of the protocol in evaluate.py. Every value here is
# the wrapper's own default (tested), so the config and the Python API agree.
_target_: ctxnet.models.CtxNetClassifier
head: per_box            # per_box (one linear head per box) | shared (one head, a mask per box)
batch_size: 64
lr: 0.002                # passed to the optimizer
weight_decay: 0.01
optimizer:               # called as optimizer(parameters, lr=..., weight_decay=...)
  _target_: torch.optim.AdamW
  _partial_: true
  fused: true            # torch's fused AdamW kernel: the loop's update to rounding, faster
                         # (foreach: true instead: the loop's update bit for bit, slower)
scheduler: null          # null: cosine annealing over max_epochs; or a partial taking the
                         # optimizer, e.g. {_target_: torch.optim.lr_scheduler.StepLR,
                         # _partial_: true, step_size: 50}
callbacks: null          # extra Lightning callbacks, each a partial (a fresh one per training),
                         # e.g. [{_target_: lightning.pytorch.callbacks.StochasticWeightAveraging,
                         # _partial_: true, swa_lrs: 0.001}]
val_fraction: 0.2        # inner validation split (stratified) for early stopping
val_split: repetitions   # with groups (cv=repetitions) hold out whole repetitions | windows |
                         # auto (repetitions where a training part holds >= 3, else windows)
patience: 25             # epochs without a better monitor value; null: train max_epochs
monitor: val_loss        # early stopping and the kept epoch: val_loss | val_acc |
                         # auto (val_acc where the split holds out repetitions, else val_loss)
acc_ties: later          # which of equally accurate epochs val_acc keeps: later | val_loss
loss_weighting: box      # box | window | steps | [w0, w1, ...] (see ctxnet.models.network)
log_scale: true          # log of positive skewed features (DWT MAV) before z-scoring
noise: 0.0               # training augmentation: Gaussian noise on standardised inputs
gain: 0.0                # training augmentation: per-channel gain jitter
channel_dropout: 0.0     # training augmentation: each electrode dropped with this probability
                         # (its inputs at the training mean); needs features: below or windows
mixup: 0.0               # training augmentation: mixup of the standardised inputs, the
                         # Beta(mixup, mixup) shares also blending each box's targets; 0: off
mixup_pairs: any         # any window of the batch, or same_class (the targets stay as they are)
label_smoothing: 0.0     # label smoothing inside every box (the training loss); 0: off
smooth_val_loss: false   # the validation loss smoothed too (what monitor val_loss watches)
encoder_lr_scale: 1.0    # the encoder's learning rate as a share of lr: 0.1 a gentler fine-tune
                         # of a pretrained encoder (pretrain=loso), 0 frozen; 1: the same
encoder_shrink: 1.0      # shrink-and-perturb of pretrained encoder weights: each parameter
encoder_perturb: 0.0     # shrink x pretrained + perturb x its fresh initialisation; 1, 0: off
ema_epochs: 0.0          # a moving average of the weights, time constant in epochs, is what
                         # is validated, kept and returned; 0: off
features: null           # null: the encoder's input as given (evaluate.py: conf/features/ for
                         # the MLP); or a _target_ extractor CtxNet applies itself to raw windows,
                         # e.g. ${features} or {_target_: ctxnet.features.DWTFeatures}: needed by
                         # dense_step and augment
dense_step: null         # samples between dense training windows cut inside runs of touching
                         # training windows (50 at 1000 Hz: every 50 ms); null: off
augment: null            # signal-domain augmentation of training windows (ctxnet.data.SignalAugment):
                         # {scale: 0.3, channel_gain: 0.1, noise: 0.05, rotate: 0}; null: off
n_copies: 0              # augmented copies per training window
input_folds: null        # with candidate features ({name: extractor}, conf/model/ctxnet_inputs.yaml):
                         # compare them on the first k OCtx selection folds only; null: all
input_criterion: sqcov   # with candidate features: what ranks them, sqcov (the best binding's inner
                         # SqCov), nll (the held-out windows' log-loss, smoother; ctxnet.models.inputs)
                         # or auto (nll where an inner fold trains on fewer than 3 repetitions)
ensemble_inputs: false   # with candidate features: the other candidates' selection networks
                         # join the final ensemble, each reading its own features (no extra cost);
                         # inner: only if the joint ensemble's inner SqCov is higher
final_epochs: null       # null: the final network stops early on val_fraction; selected: all
                         # training windows, fixed cosine schedule, the median best epoch of the
                         # selection trainings; or an int: that many epochs on all windows
inner_folds: null        # OCtx selection trainings; null: the protocol's inner_folds
inner_per_repetition: false  # OCtx selection where the splits hold out repetitions: one inner
                         # fold per training repetition (leave-one-repetition-out); window CV:
                         # inner_folds as given
reuse_selection: true    # OCtx: the selection networks join the final ensemble (no extra cost)
n_members: 1             # final networks trained and averaged (more: n x the final training)
network_seed: null       # the training's own random stream alone (initialisation, dropout, mixup,
                         # noise, gain and channel_dropout draws);
                         # null: the protocol's seed. Splits, folds and draws keep that seed, so
                         # another value under one protocol seed shows the networks' seed noise
