"""The raw window as columns: the input of a learned raw-window branch beside features."""

from __future__ import annotations

import numpy as np

from ._common import WindowFeatures


class RawWindow(WindowFeatures):
    """Every sample of every channel as one column, time-major.

    Not a feature set of its own: it hands the window to a network that learns from it,
    next to hand-made statistics, e.g. ``FeatureUnion([("td", TimeDomainFeatures()),
    ("raw", RawWindow())])`` read by :class:`ctxnet.models.encoders.HybridEncoder`, which
    takes the last ``n_samples * n_channels`` columns back as a ``(T, C)`` window
    (``conf/model/ctxnet_hybrid.yaml``). The scikit-learn baselines are not offered it.

    Attributes
    ----------
    n_samples_in_ : int
        Window length seen in ``fit``.
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    n_features_in_ : int
        Same as ``n_channels_in_`` (see :class:`DWTFeatures`).

    Notes
    -----
    Column ``t * C + c`` is sample ``t`` of channel ``c``: ``X.reshape(n, T * C)``, named
    ``t1_ch1_x, t1_ch2_x, ..., t2_ch1_x, ...``.

    Examples
    --------
    >>> X = np.arange(12.0).reshape(1, 3, 4)
    >>> RawWindow().fit_transform(X)[0, :5]
    array([0., 1., 2., 3., 4.])
    """

    def _validate_params(self, n_samples):
        pass  # no parameters: any window length

    def _stat_names(self):
        return ["x"]

    def _name_prefixes(self):
        # Time-major: each sample repeats all channels, as X.reshape(n, T * C) lays them out.
        return [f"t{t + 1}_" for t in range(self.n_samples_in_)]

    def _transform(self, X):
        return X.reshape(len(X), -1).copy()


def ends_with_raw_window(extractor, X) -> bool:
    """Whether the fitted ``extractor``'s columns end with the samples of the windows ``X``
    as :class:`RawWindow` lays them out (probed on the first windows, so any extractor)."""
    X = np.asarray(X)[:8]
    out = extractor.transform(X)
    n_raw = int(np.prod(X.shape[1:]))
    return out.shape[1] > n_raw and np.array_equal(out[:, -n_raw:], X.reshape(len(X), -1))
