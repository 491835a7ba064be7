# @package _global_
# Replay settings of contraction_intensity: the six active classes are recognised,
# class 1 (No Movement) is streamed as rest.
data:
  classes: [2, 3, 4, 5, 6, 7]
rest_class: 1
