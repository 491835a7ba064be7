# The paper's features (ctxnet.features.DWTFeatures): per DWT band (cA3, cD3, cD2, cD1)
# and channel: MAV, SSC rate and AR(3) coefficients with intercept -> 192 columns for 8 channels.
_target_: ctxnet.features.DWTFeatures
wavelet: db6
level: 3
ar_order: 3
ar_intercept: true   # keep the AR intercept as a feature (the authors' tooling does)
n_jobs: null         # threads; null = 1 (or joblib's parallel_config), -1 = all cores
