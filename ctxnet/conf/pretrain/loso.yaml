# Leave-one-subject-out pretraining (ctxnet.models.pretrain.loso_pretrain): the encoder is
# pretrained (plain head, all classes) on every other subject of the dataset, then
# fine-tuned on the target's training part. The target's windows are never seen by it.
name: loso
max_epochs: 60
patience: 10
batch_size: 128
lr: 0.002
