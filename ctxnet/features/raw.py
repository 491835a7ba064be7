"""The raw window as columns: the input of a learned raw-window branch beside features."""

from __future__ import annotations

from ._common import WindowFeatures


class RawWindow(WindowFeatures):
    """Every sample of every channel as one column, time-major, less the channel's mean.

    The window's own mean of each channel is taken off (a 1-D CNN's front end removes it
    anyway), so a recording's DC offset does not make the sample columns strictly positive,
    which the network's input scaling (``log_scale``) would take for amplitudes to log.

    Not a feature set of its own: it hands the window to a network that learns from it,
    next to hand-made statistics, e.g. ``FeatureUnion([("td", TimeDomainFeatures()),
    ("raw", RawWindow())])`` read by :class:`ctxnet.models.hybrid.HybridEncoder`, which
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
    Column ``t * C + c`` is sample ``t`` of channel ``c`` (as ``X.reshape(n, T * C)``) less
    that channel's mean over the window, named ``t1_ch1_x, t1_ch2_x, ..., t2_ch1_x, ...``.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.arange(6.0).reshape(1, 3, 2) + 100.0  # samples 100, 102, 104 of channel 1
    >>> RawWindow().fit_transform(X)[0]
    array([-2., -2.,  0.,  0.,  2.,  2.])
    """

    def _validate_params(self, n_samples):
        pass  # no parameters: any window length

    def _stat_names(self):
        return ["x"]

    def _name_prefixes(self):
        # Time-major: each sample repeats all channels, as X.reshape(n, T * C) lays them out.
        return [f"t{t + 1}_" for t in range(self.n_samples_in_)]

    def _transform(self, X):
        return (X - X.mean(axis=1, keepdims=True)).reshape(len(X), -1)

