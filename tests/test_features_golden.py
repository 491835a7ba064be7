"""Golden tests: the batched features equal a straightforward per-window computation.

The reference here is written independently of ``ctxnet.features``: a loop
over windows and channels, 1-D ``pywt.wavedec``, an explicit SSC loop and
statsmodels' ``AutoReg``, on real recordings from ``../shared/data``.

One caveat is inherent to floating point, not to the implementation: where a
recording is exactly flat (the authors' sample has quantised channels with
long runs of one value), the detail coefficients are rounding noise of order
1e-19, and any two DWT implementations (here BLAS vs pywt's C loop) order that
noise differently. SSC, a pure sign test, then differs at those steps only;
MAV and AR agree to 1e-14. The SSC check therefore allows a difference of at
most two sign changes per noise-level step of the reference band, and none
elsewhere (``ssc_slack``).
"""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import pywt
from statsmodels.tsa.ar_model import AutoReg

from ctxnet.features import DWTFeatures, TDPSDFeatures, TimeDomainFeatures

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
TOL = dict(rtol=1e-8, atol=1e-12)


def _data_file(*parts):
    path = DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"../shared/data not found: {path} is absent (CI provides it)")
    return path


def _contraction_windows(name, n_samples):
    """Non-overlapping windows of one Contraction Intensity recording (8 ch, 1000 Hz)."""
    subject = name.split("_")[0]
    raw = np.loadtxt(_data_file("contraction_intensity", subject, f"{name}.csv"), delimiter=",")
    assert raw.shape[1] == 8
    n = raw.shape[0] // n_samples
    return raw[: n * n_samples].reshape(n, n_samples, 8)


def _authors_windows(files):
    """Windows of the authors' sample: ';' separated, decimal comma, 1000 x 4 each."""
    windows = []
    for rel in files:
        text = _data_file("authors_csv_sample", *rel.split("/")).read_text()
        windows.append(np.loadtxt(io.StringIO(text.replace(",", ".")), delimiter=";"))
    return np.stack(windows)


@pytest.fixture(scope="module")
def contraction_500():
    return np.concatenate(
        [
            _contraction_windows("S1_Light_C2_R1", 500),
            _contraction_windows("S3_Hard_C6_R2", 500)[:3],
            _contraction_windows("S5_Medium_C1_R3", 500)[:3],  # rest: low amplitude
        ]
    )


@pytest.fixture(scope="module")
def contraction_1000():
    return _contraction_windows("S1_Light_C2_R1", 1000)


@pytest.fixture(scope="module")
def authors():
    X = _authors_windows(["1/1.csv", "1/2.csv", "2/1.csv"])
    assert X.shape == (3, 1000, 4)
    return X


def reference_ssc_rate(c):
    changes = 0
    for i in range(1, len(c) - 1):
        if (c[i] - c[i - 1]) * (c[i + 1] - c[i]) < 0:
            changes += 1
    return changes / (len(c) - 2)


def reference_dwt(X, wavelet="db6", level=3, order=3):
    """The authors' recipe, one window and one channel at a time.

    Returns the features and, per feature, the allowed SSC difference (zero
    for every other column; see the module docstring).
    """
    rows, slack = [], []
    for window in X:
        bands = [pywt.wavedec(window[:, ch], wavelet, level=level) for ch in range(X.shape[2])]
        row, row_slack = [], []
        for b in range(level + 1):
            for ch in range(X.shape[2]):
                c = bands[ch][b]
                row.append(np.mean(np.abs(c)))
                row.append(reference_ssc_rate(c))
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    row.extend(AutoReg(c, lags=order, trend="c").fit().params)
                noise_steps = np.count_nonzero(np.abs(np.diff(c)) <= 1e-9 * np.abs(c).max())
                row_slack += [0.0, 2 * noise_steps / (len(c) - 2)] + [0.0] * (order + 1)
        rows.append(row)
        slack.append(row_slack)
    return np.array(rows), np.array(slack)


def assert_dwt_matches(got, reference):
    ref, slack = reference
    exact = slack == 0
    np.testing.assert_allclose(got[exact], ref[exact], **TOL)
    assert np.all(np.abs(got - ref) <= slack + 1e-12)


def reference_ar_lstsq(c, order):
    """Conditional least squares written out: regress c[t] on 1, c[t-1], ..., c[t-p]."""
    design = np.column_stack(
        [np.ones(len(c) - order)] + [c[order - k : len(c) - k] for k in range(1, order + 1)]
    )
    return np.linalg.lstsq(design, c[order:], rcond=None)[0]


def reference_td(X, threshold):
    rows = []
    for window in X:
        row = []
        for ch in range(X.shape[2]):
            x = window[:, ch]
            wl = zc = ssc = 0.0
            for i in range(len(x) - 1):
                wl += abs(x[i + 1] - x[i])
                if x[i] * x[i + 1] < 0 and abs(x[i] - x[i + 1]) >= threshold:
                    zc += 1
            for i in range(1, len(x) - 1):
                left, right = x[i] - x[i - 1], x[i + 1] - x[i]
                if left * right < 0 and max(abs(left), abs(right)) >= threshold:
                    ssc += 1
            row += [np.mean(np.abs(x)), wl, zc, ssc]
        rows.append(row)
    return np.array(rows)


def reference_tdpsd_descriptors(s, power):
    """Khushaba's six log-descriptors of one series, written out with Python floats."""
    n = len(s)
    d1 = [s[i + 1] - s[i] for i in range(n - 1)]
    d2 = [d1[i + 1] - d1[i] for i in range(n - 2)]
    m0 = math.sqrt(sum(v * v for v in s)) ** power / power
    m2 = math.sqrt(sum(v * v for v in d1) / (n - 1)) ** power / power
    m4 = math.sqrt(sum(v * v for v in d2) / (n - 1)) ** power / power
    sparseness = m0 / math.sqrt(abs((m0 - m2) * (m0 - m4)))
    irregularity = m2 / math.sqrt(m0 * m4)
    wl_ratio = sum(abs(v) for v in d1) / sum(abs(v) for v in d2)
    return [math.log(abs(v)) for v in (m0, m0 - m2, m0 - m4, sparseness, irregularity, wl_ratio)]


def reference_tdpsd(X, power=0.1):
    """The orientation of each descriptor between x and log(x**2 + eps), channel-major."""
    rows = []
    for window in X:
        row = []
        for ch in range(X.shape[2]):
            x = [float(v) for v in window[:, ch]]
            a = reference_tdpsd_descriptors(x, power)
            b = reference_tdpsd_descriptors([math.log(v * v + 2.0**-52) for v in x], power)
            row += [-2 * ai * bi / (ai * ai + bi * bi) for ai, bi in zip(a, b, strict=True)]
        rows.append(row)
    return np.array(rows)


def test_dwt_features_match_reference_contraction(contraction_500):
    got = DWTFeatures().fit_transform(contraction_500)
    assert got.shape == (len(contraction_500), 192)
    reference = reference_dwt(contraction_500)
    assert not reference[1].any(), "these recordings have no flat stretches"
    assert_dwt_matches(got, reference)


def test_dwt_features_match_reference_1000_samples(contraction_1000):
    got = DWTFeatures().fit_transform(contraction_1000)
    assert_dwt_matches(got, reference_dwt(contraction_1000))


def test_dwt_features_match_reference_authors_sample(authors):
    got = DWTFeatures().fit_transform(authors)
    assert got.shape == (3, 4 * 4 * 6)
    reference = reference_dwt(authors)
    assert reference[1].any(), "2/1.csv has a quantised channel with flat stretches"
    assert_dwt_matches(got, reference)


def test_dwt_other_settings_match_reference(contraction_500):
    X = contraction_500[:3]
    got = DWTFeatures(wavelet="sym4", level=4, ar_order=2).fit_transform(X)
    assert_dwt_matches(got, reference_dwt(X, "sym4", 4, 2))


def test_ar_matches_explicit_least_squares(authors):
    """A second, statsmodels-free reference for the AR columns."""
    got = DWTFeatures().fit_transform(authors).reshape(3, 4, 4, 6)
    for w, window in enumerate(authors):
        for ch in range(4):
            for b, c in enumerate(pywt.wavedec(window[:, ch], "db6", level=3)):
                np.testing.assert_allclose(got[w, b, ch, 2:], reference_ar_lstsq(c, 3), **TOL)


@pytest.mark.parametrize("order", [1, 5])
def test_other_ar_orders_match_explicit_least_squares(contraction_500, order):
    """AR orders below and above the kernel's block of four lags."""
    X = contraction_500[:2]
    got = DWTFeatures(ar_order=order).fit_transform(X).reshape(2, 4, 8, order + 3)
    for w, window in enumerate(X):
        for ch in range(8):
            for b, c in enumerate(pywt.wavedec(window[:, ch], "db6", level=3)):
                np.testing.assert_allclose(got[w, b, ch, 2:], reference_ar_lstsq(c, order), **TOL)


def test_ar_intercept_false_drops_only_the_intercept(authors):
    full = DWTFeatures().fit_transform(authors).reshape(3, 16, 6)
    slim = DWTFeatures(ar_intercept=False).fit_transform(authors).reshape(3, 16, 5)
    np.testing.assert_array_equal(slim, full[:, :, [0, 1, 3, 4, 5]])


@pytest.mark.parametrize("threshold", [0.0, 0.01])
def test_td_features_match_reference(contraction_500, threshold):
    X = contraction_500[:4]
    got = TimeDomainFeatures(threshold=threshold).fit_transform(X)
    np.testing.assert_allclose(got, reference_td(X, threshold), **TOL)


def test_td_features_match_reference_authors_sample(authors):
    got = TimeDomainFeatures(threshold=0.005).fit_transform(authors)
    np.testing.assert_allclose(got, reference_td(authors, 0.005), **TOL)


@pytest.mark.parametrize("power", [0.1, 0.5])
def test_tdpsd_features_match_reference(contraction_500, power):
    X = contraction_500[[0, 1, -4, -1]]  # light and hard contractions, and rest
    got = TDPSDFeatures(power=power).fit_transform(X)
    np.testing.assert_allclose(got, reference_tdpsd(X, power), **TOL)
    assert np.all(np.abs(got) <= 1)


def test_tdpsd_features_match_reference_authors_sample(authors):
    np.testing.assert_allclose(TDPSDFeatures().fit_transform(authors), reference_tdpsd(authors),
                               **TOL)


def test_tdpsd_features_match_reference_3dc_integers():
    """3DC samples are integers with many exact zeros: log(0 + eps) is part of the recipe."""
    path = _data_file("3dc", "Participant1", "train", "EMG", "3dc_EMG_gesture_0_2.txt")
    raw = np.loadtxt(path, delimiter=",")[:1500].reshape(3, 500, 10)
    assert (raw == 0).any()
    np.testing.assert_allclose(TDPSDFeatures().fit_transform(raw), reference_tdpsd(raw), **TOL)


def reference_pattern(X, floor=1e-12):
    """Per window and channel, from the definition (loops, no shared code)."""
    n, _, C = X.shape
    out = np.empty((n, 2 * C))
    for w in range(n):
        logs = []
        for c in range(C):
            x = X[w, :, c]
            mav = max(sum(abs(v) for v in x) / len(x), floor)
            wl = max(sum(abs(x[i + 1] - x[i]) for i in range(len(x) - 1)), floor)
            logs.append((np.log(mav), np.log(wl)))
        mean_mav = sum(a for a, _ in logs) / C
        mean_wl = sum(b for _, b in logs) / C
        for c, (a, b) in enumerate(logs):
            out[w, 2 * c], out[w, 2 * c + 1] = a - mean_mav, b - mean_wl
    return out


def test_spatial_pattern_matches_reference(contraction_500, authors):
    from ctxnet.features import SpatialPattern

    for X in (contraction_500[:4], authors):
        np.testing.assert_allclose(SpatialPattern().fit_transform(X), reference_pattern(X),
                                   **TOL)


def test_spatial_pattern_golden_values_and_invariance():
    """Hand-computed: channel 0 of amplitude 1, channel 1 of amplitude 4 (a square wave):
    log MAV 0 and log 4, their mean log 2, so the pattern is -log 2 and +log 2."""
    from ctxnet.features import SpatialPattern

    square = np.array([1.0, -1.0, 1.0, -1.0])
    X = np.stack([square, 4 * square], axis=1)[None]  # (1, 4, 2)
    got = SpatialPattern().fit_transform(X)
    half = np.log(2.0)
    np.testing.assert_allclose(got, [[-half, -half, half, half]], rtol=0, atol=1e-12)
    rng = np.random.default_rng(3)
    W = rng.standard_normal((5, 300, 6))
    for gain in (0.01, 3.0, 250.0):  # a global gain cancels; a channel's own does not
        np.testing.assert_allclose(SpatialPattern().fit_transform(gain * W),
                                   SpatialPattern().fit_transform(W), atol=1e-12)
    one = W.copy()
    one[:, :, 0] *= 3.0
    assert not np.allclose(SpatialPattern().fit_transform(one), SpatialPattern().fit_transform(W))
    dead = W.copy()
    dead[:, :, 2] = 0.0  # a dead channel: the floor, finite
    assert np.isfinite(SpatialPattern().fit_transform(dead)).all()
    assert np.array_equal(SpatialPattern().fit_transform(W[:, :, :1]), np.zeros((5, 2)))
