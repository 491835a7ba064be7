# SVC, RBF kernel, one-vs-one (SVR); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: svr
random_state: ${seed}  # the run's seed (replay.yaml); an override of this key wins
