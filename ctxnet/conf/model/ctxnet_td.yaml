# ctxnet_ensemble on the time-domain set alone (Hudgins MAV, WL, ZC, SSC;
# conf/features/td.yaml), the set ctxnet_inputs' inner validation chose in 65-88 % of its
# fits (docs/ctxnet-benchmark.md). One input set, so LOSO pretraining (pretrain=loso,
# conf/pretrain/loso.yaml) can start its encoder: candidate sets (ctxnet_inputs) differ in
# width and would each need their own. Half the selection trainings of ctxnet_inputs.
#   python evaluate.py model@networks.ctxnet=ctxnet_td pretrain=loso 'classifiers=[ctxnet]' ...
#   python train.py model=ctxnet_td pretrain=loso data=contraction_intensity ...
defaults:
  - ctxnet_ensemble
  - override /features@features: td
  - _self_
