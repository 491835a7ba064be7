# The force-invariant spatial pattern alone (ctxnet.features.SpatialPattern): log MAV and
# log WL of each channel less their mean over the channels, 2 columns per channel.
_target_: ctxnet.features.SpatialPattern
floor: 1.0e-12
