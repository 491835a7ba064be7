"""Property tests (hypothesis) of the feature extractors and of the kernel's DWT."""

from __future__ import annotations

import numpy as np
import pywt
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.features._wavelet import wavedec

SETTINGS = settings(max_examples=30, deadline=None)
seeds = st.integers(0, 2**32 - 1)


def gaussian(seed, shape):
    return np.random.default_rng(seed).standard_normal(shape)


def split(features, n_windows, n_bands, n_channels):
    """(window, band, channel, [mav, ssc, ar0, ar1..])"""
    return features.reshape(n_windows, n_bands, n_channels, -1)


@SETTINGS
@given(
    wavelet=st.sampled_from(["haar", "db2", "db6", "sym5", "coif2", "bior3.5"]),
    n_samples=st.integers(4, 700),
    level=st.integers(1, 6),
    n_windows=st.integers(1, 12),
    n_channels=st.integers(1, 9),
    seed=seeds,
)
def test_kernel_dwt_equals_pywt(wavelet, n_samples, level, n_windows, n_channels, seed):
    """The kernel's DWT (blocks of up to 64 series, windows split across blocks) is pywt's."""
    w = pywt.Wavelet(wavelet)
    level = min(level, pywt.dwt_max_level(n_samples, w.dec_len))
    if level < 1:
        return
    X = gaussian(seed, (n_windows, n_samples, n_channels))
    bands = wavedec(X, w, level)
    reference = pywt.wavedec(X, w, level=level, axis=1)
    assert [b.shape for b in bands] == [r.shape for r in reference]
    for got, ref in zip(bands, reference, strict=True):
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


@SETTINGS
@given(seed=seeds, exponent=st.integers(-6, 6), sign=st.sampled_from([1.0, -1.0]))
def test_dwt_features_under_exact_gain(seed, exponent, sign):
    """Gains of +-2**k are exact in floating point, so the invariants hold exactly."""
    X = gaussian(seed, (3, 200, 2))
    gain = sign * 2.0**exponent
    f = DWTFeatures().fit(X)
    a = split(f.transform(X), 3, 4, 2)
    b = split(f.transform(gain * X), 3, 4, 2)
    np.testing.assert_array_equal(b[..., 0], abs(gain) * a[..., 0])  # MAV ~ |gain|
    np.testing.assert_array_equal(b[..., 1], a[..., 1])  # SSC unchanged
    np.testing.assert_allclose(b[..., 2], gain * a[..., 2], rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(b[..., 3:], a[..., 3:], rtol=1e-12, atol=1e-13)


@SETTINGS
@given(seed=seeds, gain=st.floats(1e-3, 1e3))
def test_dwt_features_under_any_gain(seed, gain):
    X = gaussian(seed, (2, 300, 3))
    f = DWTFeatures(ar_intercept=False).fit(X)
    a = split(f.transform(X), 2, 4, 3)
    b = split(f.transform(gain * X), 2, 4, 3)
    np.testing.assert_allclose(b[..., 0], gain * a[..., 0], rtol=1e-12)
    # Intercept-free AR coefficients do not depend on the amplitude.
    np.testing.assert_allclose(b[..., 2:], a[..., 2:], rtol=1e-8, atol=1e-10)


@SETTINGS
@given(
    X=arrays(
        np.float64,
        st.tuples(st.integers(1, 3), st.integers(88, 160), st.integers(1, 3)),
        elements=st.floats(-1e3, 1e3, allow_subnormal=False) | st.sampled_from([0.0, 1.0]),
    )
)
def test_dwt_features_on_arbitrary_input(X):
    """Any finite input, flat and repeated values included: finite output, SSC a rate."""
    out = split(DWTFeatures().fit_transform(X), X.shape[0], 4, X.shape[2])
    assert np.isfinite(out).all()
    assert np.all((out[..., 1] >= 0) & (out[..., 1] <= 1))
    assert np.all(out[..., 0] >= 0)


@SETTINGS
@given(
    X=arrays(
        np.float64,
        st.tuples(st.integers(1, 3), st.integers(3, 80), st.integers(1, 3)),
        elements=st.floats(-10, 10, allow_subnormal=False) | st.sampled_from([0.0, 0.5]),
    ),
    thresholds=st.lists(st.floats(0, 5), min_size=2, max_size=2),
)
def test_td_counts_bounded_and_monotone_in_threshold(X, thresholds):
    n = X.shape[1]
    low, high = sorted(thresholds)
    a = TimeDomainFeatures(threshold=low).fit_transform(X).reshape(*X.shape[::2], 4)
    b = TimeDomainFeatures(threshold=high).fit_transform(X).reshape(*X.shape[::2], 4)
    assert np.all((a[..., 2] >= 0) & (a[..., 2] <= n - 1))  # ZC
    assert np.all((a[..., 3] >= 0) & (a[..., 3] <= n - 2))  # SSC
    assert np.all(b[..., 2:] <= a[..., 2:])  # a higher threshold never counts more
    np.testing.assert_array_equal(a[..., :2], b[..., :2])  # MAV, WL ignore it


@SETTINGS
@given(seed=seeds, gain=st.floats(1e-3, 1e3))
def test_td_amplitude_features_scale(seed, gain):
    X = gaussian(seed, (2, 150, 2))
    a = TimeDomainFeatures().fit_transform(X).reshape(2, 2, 4)
    b = TimeDomainFeatures().fit_transform(gain * X).reshape(2, 2, 4)
    np.testing.assert_allclose(b[..., :2], gain * a[..., :2], rtol=1e-12)
