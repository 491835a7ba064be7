# Gaussian naive Bayes (NB); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: nb
random_state: ${seed}  # the run's seed (replay.yaml); an override of this key wins
