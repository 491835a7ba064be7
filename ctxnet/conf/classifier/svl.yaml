# SVC, linear kernel, one-vs-one (SVL); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: svl
random_state: ${seed}  # the run's seed (replay.yaml); an override of this key wins
