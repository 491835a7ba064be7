# 1-nearest neighbour (NN); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: nn
random_state: ${seed}  # the run's seed (replay.yaml); an override of this key wins
