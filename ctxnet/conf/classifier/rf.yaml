# Random forest, 20 trees (the paper's RF); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: rf
random_state: ${seed}  # the run's seed (replay.yaml); an override of this key wins
