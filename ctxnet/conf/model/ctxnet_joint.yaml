# ctxnet_inputs with a third candidate input set, Hudgins' set and Khushaba's TD-PSD side
# by side (conf/features/td_tdpsd.yaml), and the joint ensemble across input sets chosen
# by OCtx's inner validation fit by fit (ensemble_inputs: inner; ctxnet.models.members):
# the selection networks of every candidate that trained all its folds, averaged in
# probability, join the winner's ensemble only where their inner SqCov beats the winner's
# alone. Session 18: the first configuration since session 10 to pass the development
# rule; over all folds it meets the goal under contraction_intensity window CV (error
# ratio 0.30) and falls behind the baseline repetition-wise (1.11), at 1.21x the time of
# ctxnet_inputs: an option, not the default (docs/ctxnet-benchmark.md, "Ensembles across
# input sets, in the package"). A third candidate that cannot win still stops early.
#   python evaluate.py model@networks.ctxnet=ctxnet_joint 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet_inputs
  - /features@features.td_tdpsd: td_tdpsd
  - _self_
ensemble_inputs: inner
