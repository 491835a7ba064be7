# Khushaba's time-domain power spectral descriptors (ctxnet.features.TDPSDFeatures;
# Al-Timemy et al. 2016, the signalset-3 authors): per channel the orientation of six
# spectral-moment descriptors between x and log(x^2) -> 48 columns for 8 channels.
_target_: ctxnet.features.TDPSDFeatures
power: 0.1           # moment compression m**power / power (the authors' lambda)
n_jobs: null
