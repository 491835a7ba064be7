# One GPU: deterministic algorithms and a fixed cuBLAS workspace (CUBLAS_WORKSPACE_CONFIG,
# set where the trainer is built) make runs repeatable on one GPU; results differ from the
# CPU's in the last bits (other kernels).
defaults:
  - default
  - _self_
accelerator: gpu
devices: 1
