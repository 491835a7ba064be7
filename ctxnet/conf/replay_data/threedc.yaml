# @package _global_
# Replay settings of 3DC: the six movements contraction_intensity also has (in its
# order), class 0 (No Motion) streamed as rest; 8 repetitions, no force levels.
data:
  classes: [2, 4, 6, 5, 9, 8]
rest_class: 0
