# Hudgins' classical time-domain set (ctxnet.features.TimeDomainFeatures):
# per channel MAV, WL, ZC and SSC -> 32 columns for 8 channels.
_target_: ctxnet.features.TimeDomainFeatures
threshold: 0.0       # ZC/SSC noise threshold in signal units
n_jobs: null
