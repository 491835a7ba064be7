# CtxNet (ctxnet.models.CtxNetClassifier): shared encoder -> masked per-box heads, trained
# jointly. The encoder comes from conf/encoder/ (encoder=mlp|cnn1d|tcn), max_epochs and the
# other Lightning Trainer arguments from conf/trainer/; the binding from the method
# (plain | rctx | octx) of train.py or of the protocol in evaluate.py.
_target_: ctxnet.models.CtxNetClassifier
head: per_box            # per_box (one linear head per box) | shared (one head, a mask per box)
batch_size: 64
lr: 0.002                # AdamW, cosine schedule over max_epochs
weight_decay: 0.01
val_fraction: 0.2        # inner validation split (stratified) for early stopping
patience: 25             # epochs without a better monitor value; null: train max_epochs
monitor: val_loss        # early stopping and the kept epoch: val_loss | val_acc (ties: later)
loss_weighting: box      # box | window | steps | [w0, w1, ...] (see ctxnet.models.network)
log_scale: true          # log of positive skewed features (DWT MAV) before z-scoring
noise: 0.0               # training augmentation: Gaussian noise on standardised inputs
gain: 0.0                # training augmentation: per-channel gain jitter
inner_folds: null        # OCtx selection trainings; null: the protocol's inner_folds
reuse_selection: true    # OCtx: the selection networks join the final ensemble (no extra cost)
n_members: 1             # final networks trained and averaged (more: n x the final training)
