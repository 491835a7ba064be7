"""Rest rejection: a rest-vs-active model that vetoes segments the detector opened at rest.

The envelope detector (:mod:`~ctxnet.online.detector`) sees amplitude only, and at rest
the amplitude of one user varies by a factor of 1.4-3.2 between recordings (measured on
contraction_intensity), while a Light contraction may barely exceed it. A detector
sensitive enough for Light contractions therefore also fires at rest. :class:`RestVeto`
adds specificity from the signal's shape: a scikit-learn pipeline (log time-domain
features, standardised, balanced logistic regression) fitted on the user's rest
recordings ("No Movement") against the windows of the active classes. The controller asks
it about every detected segment before the box classifier: when the segment's mean
probability of rest reaches ``threshold`` the segment is *vetoed* (a ``vetoed`` event, no
state change). It is independent of the recognizer, so it works the same for the
scikit-learn context recognizers and CtxNet.

Design choice: a separate model rather than a rest class in every box classifier keeps
the recognizers, their bindings and the offline protocol unchanged. Logistic regression
was chosen over LDA on the development subjects contraction_intensity S1, S2 (held-out
repetition: rest windows called active 0.0 % / 18.9 % vs 12.1 % / 25.8 %, Light windows
called rest 0 % / 8.7 % vs 0 % / 7.6 %).
"""

from __future__ import annotations

import numpy as np
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler

from ctxnet.features import TimeDomainFeatures

REST, ACTIVE = 1, 0


def _log_magnitude(X):
    # Amplitude features span decades between users and forces: compare them on a log scale.
    return np.log(np.abs(X) + 1e-9)


class RestVeto:
    """Rest-vs-active model over windows ``(n, T, C)``.

    Parameters
    ----------
    threshold : float
        A segment whose windows' mean probability of rest is at least this is vetoed;
        in (0, 1].
    C : float
        Inverse regularisation strength of the logistic regression.
    """

    def __init__(self, threshold: float = 0.5, C: float = 1.0):
        if not 0 < threshold <= 1:
            raise ValueError(f"veto threshold must be in (0, 1], got {threshold}")
        if not C > 0:
            raise ValueError(f"veto C must be > 0, got {C}")
        self.threshold = float(threshold)
        self.C = float(C)
        self.model_ = None

    def fit(self, rest_windows: np.ndarray, active_windows: np.ndarray) -> RestVeto:
        """Fit on rest windows against active windows (both ``(n, T, C)``, same T and C)."""
        rest_windows, active_windows = np.asarray(rest_windows), np.asarray(active_windows)
        if rest_windows.ndim != 3 or active_windows.ndim != 3 or not len(rest_windows) \
                or not len(active_windows) or rest_windows.shape[1:] != active_windows.shape[1:]:
            raise ValueError("the rest veto needs rest and active windows (n, T, C) of one shape; "
                             f"got {rest_windows.shape} and {active_windows.shape}")
        X = np.concatenate([rest_windows, active_windows])
        y = np.r_[np.full(len(rest_windows), REST), np.full(len(active_windows), ACTIVE)]
        self.model_ = make_pipeline(
            TimeDomainFeatures(), FunctionTransformer(_log_magnitude), StandardScaler(),
            LogisticRegression(C=self.C, class_weight="balanced", max_iter=2000))
        self.model_.fit(X, y)
        self.window_shape_ = tuple(X.shape[1:])
        return self

    def rest_probability(self, windows: np.ndarray) -> float:
        """Mean probability of rest over a segment's windows ``(n, T, C)``."""
        if self.model_ is None:
            raise RuntimeError("the rest veto is not fitted: call fit(rest, active) first")
        windows = np.asarray(windows)
        if windows.shape[1:] != self.window_shape_:
            raise ValueError(f"the rest veto was fitted on windows of shape {self.window_shape_}, "
                             f"got {windows.shape[1:]}")
        column = list(self.model_.classes_).index(REST)
        return float(self.model_.predict_proba(windows)[:, column].mean())

    def vetoes(self, windows: np.ndarray) -> tuple[bool, float]:
        """Whether the segment is rest (vetoed) and its mean probability of rest."""
        p = self.rest_probability(windows)
        return p >= self.threshold, p
