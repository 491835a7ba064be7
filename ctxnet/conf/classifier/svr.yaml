# SVC, RBF kernel, one-vs-one (SVR); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: svr
random_state: ${oc.select:seed,0}  # the run's seed (replay.yaml; 0 alone); an override wins
