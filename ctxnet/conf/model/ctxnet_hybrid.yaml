# ctxnet_auto with a learned raw-window branch beside the features (issue "CtxNet that
# wins", lever 4): each candidate input set is followed by the window's samples
# (ctxnet.features.RawWindow), and the hybrid encoder (conf/encoder/hybrid.yaml) reads the
# features with the MLP and the window with the 1-D CNN, the two embeddings side by side
# before the box heads. Everything else is ctxnet_auto's (tested): the same candidates,
# the same inner-validation choice, dense windows, fixed-schedule final members. Session
# 25 measured it on the development subjects (docs/ctxnet-benchmark.md, "Session 25").
#   python evaluate.py model@networks.ctxnet=ctxnet_hybrid 'classifiers=[ctxnet]' 'methods=[octx]' ...
defaults:
  - ctxnet
  - override /encoder@_global_.encoder: hybrid
  - _self_
features:
  dwt_td:              # conf/features/dwt_td.yaml, then the raw window
    _target_: sklearn.pipeline.FeatureUnion
    _convert_: all
    transformer_list:
      - - dwt
        - _target_: ctxnet.features.DWTFeatures
          wavelet: db6
          level: 3
          ar_order: 3
          ar_intercept: true
      - - td
        - _target_: ctxnet.features.TimeDomainFeatures
          threshold: 0.0
      - - raw
        - _target_: ctxnet.features.RawWindow
  td:                  # conf/features/td.yaml, then the raw window
    _target_: sklearn.pipeline.FeatureUnion
    _convert_: all
    transformer_list:
      - - td
        - _target_: ctxnet.features.TimeDomainFeatures
          threshold: 0.0
      - - raw
        - _target_: ctxnet.features.RawWindow
dense_step: 100          # as conf/model/ctxnet_inputs.yaml
final_epochs: selected
n_members: 3
monitor: auto            # as conf/model/ctxnet_auto.yaml
