"""Feature extractors over batches of sEMG windows ``(n_windows, n_samples, n_channels)``.

- :class:`DWTFeatures`: the paper's features, MAV, SSC and AR coefficients of
  each DWT band (db6, 3 levels: 192 columns for 8 channels).
- :class:`TimeDomainFeatures`: Hudgins' classical MAV, WL, ZC and SSC.
- :class:`TDPSDFeatures`: Khushaba's time-domain power spectral descriptors
  (TD-PSD), six per channel, designed for robustness to the force level.
- :class:`SpatialPattern`: the log MAV and log WL of each channel less their mean over
  the channels, invariant to a global gain (two per channel; beside Hudgins' set in
  ``conf/features/td_pattern.yaml``).
- :class:`RawWindow`: the window's samples as columns, for a learned raw-window branch
  beside the features (:class:`ctxnet.models.hybrid.HybridEncoder`); not a feature set
  of its own, so not in :data:`FEATURES`.

All are scikit-learn transformers (``conf/features/dwt_td.yaml`` puts them side by side
in a :class:`sklearn.pipeline.FeatureUnion`) returning ``(n_windows, n_features)``
float64 arrays, so they go first in a ``sklearn.pipeline.Pipeline``. Configs
pick one by name through :data:`FEATURES` / :func:`make_features`, or by
``_target_`` (``conf/features/*.yaml``).
"""

from .channels import column_channels
from .dwt import DWTFeatures
from .pattern import SpatialPattern
from .raw import RawWindow
from .spec import features_from_spec, features_to_spec
from .td import TimeDomainFeatures
from .tdpsd import TDPSDFeatures

FEATURES = {"dwt": DWTFeatures, "td": TimeDomainFeatures, "tdpsd": TDPSDFeatures,
            "pattern": SpatialPattern}


def make_features(name, **params):
    """Build the feature extractor registered as ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`FEATURES` (``"dwt"``, ``"td"``, ``"tdpsd"`` or ``"pattern"``).
    **params
        Constructor parameters of that extractor.

    Returns
    -------
    DWTFeatures, TimeDomainFeatures, TDPSDFeatures or SpatialPattern

    Raises
    ------
    ValueError
        If ``name`` is not registered.
    """
    try:
        cls = FEATURES[name]
    except (KeyError, TypeError):
        raise ValueError(f"features name must be one of {sorted(FEATURES)}; got {name!r}") from None
    return cls(**params)


__all__ = [
    "DWTFeatures",
    "FEATURES",
    "RawWindow",
    "SpatialPattern",
    "TDPSDFeatures",
    "TimeDomainFeatures",
    "column_channels",
    "features_from_spec",
    "features_to_spec",
    "make_features",
]
