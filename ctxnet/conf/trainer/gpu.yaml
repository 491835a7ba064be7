# One GPU (results are then not bit-identical between runs: CUDA kernels differ).
defaults:
  - default
  - _self_
accelerator: gpu
devices: 1
