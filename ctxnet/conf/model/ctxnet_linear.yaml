# ctxnet_joint with a fourth candidate: a linear model (the MLP encoder without hidden
# layers, so each box head is a multinomial logistic regression on the standardised
# features, with the encoder's input dropout) on Hudgins' set and Khushaba's TD-PSD side
# by side, the linear SVM's best input set. prune: false trains all its selection folds
# even where it cannot win alone, so that the joint ensemble chosen by OCtx's inner
# validation (ensemble_inputs: inner) can weigh it beside the MLPs (ctxnet.models.inputs).
# Session 19: it failed the development rule (contraction_intensity repetition-wise
# -0.008; docs/ctxnet-benchmark.md), measured before monitor: auto.
#   python evaluate.py model@networks.ctxnet=ctxnet_linear 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet_joint
  - /features@features.linear.features: td_tdpsd
  - _self_
features:
  linear:
    encoder_params:
      hidden: []
    prune: false
