# SVC, linear kernel, one-vs-one (SVL); scikit-learn defaults otherwise.
_target_: ctxnet.recognizers.make_classifier
name: svl
random_state: ${oc.select:seed,0}  # the run's seed (replay.yaml; 0 alone); an override wins
