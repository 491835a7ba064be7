# ctxnet_dense with the two levers that moved the development subjects in session 7 (README,
# "CtxNet against the best scikit-learn recognizer"): the final networks train on all
# training windows for the median best epoch of the OCtx selection trainings (fixed cosine
# schedule, no early-stopping split), and three of them are averaged with the selection
# networks. Over all folds of contraction_intensity: window CV 0.9930 vs SVL 0.9920 (error
# ratio 0.87), repetition-wise 0.9494 vs 0.9519; its 10-subject run took 32.5 min (budget 30);
# 3DC and the synthetic demo not yet rerun, so the benchmark's default is still ctxnet_dense.
#   python train.py model=ctxnet_ensemble data=contraction_intensity 'data.classes=[2,3,4,5,6,7]'
#   python evaluate.py model@networks.ctxnet=ctxnet_ensemble 'classifiers=[svl,ctxnet]' ...
defaults:
  - ctxnet_dense
  - _self_
final_epochs: selected
n_members: 3
