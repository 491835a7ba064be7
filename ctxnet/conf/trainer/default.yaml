# Arguments of lightning.Trainer for CtxNet (CPU, deterministic seeding by the wrapper).
# Early stopping and the inner validation split are model settings (conf/model/ctxnet.yaml).
max_epochs: 150
accelerator: cpu
devices: 1
precision: 32-true
gradient_clip_val: null
log_every_n_steps: 5
enable_progress_bar: false   # train.py prints a line per training stage, evaluate.py a bar
