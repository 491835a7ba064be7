"""Estimator API, shapes, names, errors and determinism of ctxnet.features."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import pywt
from sklearn.base import clone
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.exceptions import NotFittedError
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from ctxnet.features import (
    FEATURES,
    DWTFeatures,
    SpatialPattern,
    TDPSDFeatures,
    TimeDomainFeatures,
    make_features,
)

CONF = Path(__file__).resolve().parents[1] / "conf" / "features"


def windows(n_windows=6, n_samples=500, n_channels=8, seed=0):
    return np.random.default_rng(seed).standard_normal((n_windows, n_samples, n_channels))


# --- names and column order -------------------------------------------------


def test_dwt_names_192_band_major():
    names = DWTFeatures().fit(windows()).get_feature_names_out()
    assert len(names) == 192 and len(set(names)) == 192
    assert list(names[:7]) == [
        "cA3_ch1_mav", "cA3_ch1_ssc", "cA3_ch1_ar0", "cA3_ch1_ar1", "cA3_ch1_ar2",
        "cA3_ch1_ar3", "cA3_ch2_mav",
    ]  # fmt: skip
    assert names[48] == "cD3_ch1_mav" and names[-1] == "cD1_ch8_ar3"


def test_dwt_columns_follow_names():
    X = windows(2)
    f = DWTFeatures().fit(X)
    row = dict(zip(f.get_feature_names_out(), f.transform(X)[1], strict=True))
    cD2 = pywt.wavedec(X[1, :, 4], "db6", level=3)[2]
    assert row["cD2_ch5_mav"] == pytest.approx(np.mean(np.abs(cD2)), rel=1e-12)


def test_dwt_without_intercept_has_160_columns():
    f = DWTFeatures(ar_intercept=False).fit(windows())
    names = f.get_feature_names_out()
    assert len(names) == 160 and not any(n.endswith("_ar0") for n in names)
    assert f.transform(windows()).shape == (6, 160)


def test_names_take_channel_names():
    f = TimeDomainFeatures().fit(windows(n_channels=2))
    assert list(f.get_feature_names_out(["flexor", "extensor"])) == [
        "flexor_mav", "flexor_wl", "flexor_zc", "flexor_ssc",
        "extensor_mav", "extensor_wl", "extensor_zc", "extensor_ssc",
    ]  # fmt: skip
    with pytest.raises(ValueError, match="input_features"):
        f.get_feature_names_out(["only one"])


@pytest.mark.parametrize("n_channels", [1, 3, 12])
@pytest.mark.parametrize("n_samples", [88, 257, 1000])
def test_shapes_for_other_channel_counts(n_channels, n_samples):
    X = windows(3, n_samples, n_channels)
    dwt = DWTFeatures().fit(X)
    out = dwt.transform(X)
    assert out.shape == (3, 4 * n_channels * 6) == (3, len(dwt.get_feature_names_out()))
    assert out.dtype == np.float64 and np.isfinite(out).all()
    assert TimeDomainFeatures().fit_transform(X).shape == (3, 4 * n_channels)


def test_other_wavelet_level_order():
    f = DWTFeatures(wavelet="db4", level=2, ar_order=2).fit(windows())
    names = f.get_feature_names_out()
    assert len(names) == 3 * 8 * 5 and names[0] == "cA2_ch1_mav" and names[-1] == "cD1_ch8_ar2"


# --- scikit-learn conventions -------------------------------------------------


def test_clone_and_params():
    f = DWTFeatures(level=2, ar_intercept=False)
    g = clone(f)
    assert g.get_params() == f.get_params() and not hasattr(g, "n_channels_in_")
    assert repr(g) == "DWTFeatures(ar_intercept=False, level=2)"


def test_fit_records_shape_and_returns_self():
    f = DWTFeatures()
    assert f.fit(windows(n_samples=600, n_channels=5)) is f
    assert (f.n_samples_in_, f.n_channels_in_) == (600, 5)


@pytest.mark.parametrize("extractor", [DWTFeatures(), TimeDomainFeatures(threshold=0.1)])
def test_pipeline_end_to_end(extractor):
    rng = np.random.default_rng(1)
    y = np.repeat([0, 1, 2], 20)
    # Classes differ in amplitude of the channels, which both feature sets see.
    X = rng.standard_normal((60, 500, 4)) * (1 + y[:, None, None] * np.arange(1, 5))
    pipe = make_pipeline(extractor, StandardScaler(), LinearDiscriminantAnalysis())
    pipe.fit(X, y)
    assert pipe.score(X, y) > 0.9
    assert len(pipe[:-1].get_feature_names_out()) == pipe[0].transform(X[:1]).shape[1]


def test_pandas_output():
    pd = pytest.importorskip("pandas")
    out = DWTFeatures().set_output(transform="pandas").fit_transform(windows(2))
    assert isinstance(out, pd.DataFrame) and out.columns[0] == "cA3_ch1_mav"


def test_float32_and_lists_are_accepted():
    X = windows(2, 200, 3)
    ref = DWTFeatures().fit_transform(X.astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(DWTFeatures().fit_transform(X.astype(np.float32)), ref)
    np.testing.assert_array_equal(TimeDomainFeatures().fit_transform(X.tolist()),
                                  TimeDomainFeatures().fit_transform(X))  # fmt: skip


# --- registry and configs -----------------------------------------------------


def test_registry():
    assert FEATURES == {"dwt": DWTFeatures, "td": TimeDomainFeatures, "tdpsd": TDPSDFeatures,
                        "pattern": SpatialPattern}
    f = make_features("dwt", level=2)
    assert isinstance(f, DWTFeatures) and f.level == 2
    with pytest.raises(ValueError, match="features name must be one of"):
        make_features("wavelet packets")


@pytest.mark.parametrize("name", ["dwt", "td", "tdpsd"])
def test_hydra_configs_build_the_defaults(name):
    instantiate = pytest.importorskip("hydra.utils").instantiate
    OmegaConf = pytest.importorskip("omegaconf").OmegaConf
    f = instantiate(OmegaConf.load(CONF / f"{name}.yaml"))
    assert type(f) is FEATURES[name]
    assert f.get_params() == FEATURES[name]().get_params()


@pytest.mark.parametrize("name, parts", [("dwt_td", (DWTFeatures, TimeDomainFeatures)),
                                          ("td_tdpsd", (TimeDomainFeatures, TDPSDFeatures)),
                                          ("td_pattern", (TimeDomainFeatures, SpatialPattern))])
def test_side_by_side_configs_are_their_parts_in_order(name, parts):
    instantiate = pytest.importorskip("hydra.utils").instantiate
    OmegaConf = pytest.importorskip("omegaconf").OmegaConf
    union = instantiate(OmegaConf.load(CONF / f"{name}.yaml"))
    X = windows(3)
    expected = np.hstack([cls().fit_transform(X) for cls in parts])
    np.testing.assert_array_equal(union.fit_transform(X), expected)


# --- errors name the field at fault ---------------------------------------------


@pytest.mark.parametrize(
    "X, match",
    [
        (np.zeros((500, 8)), r"X must be 3-D .*ndim=2.*X\[np.newaxis\]"),
        (np.zeros((2, 500, 8, 1)), "X must be 3-D"),
        (np.zeros((0, 500, 8)), "at least one window"),
        (np.array([[["a"]]]), "X must hold real numbers"),
        (np.zeros(3, dtype=complex).reshape(1, 3, 1), "X must hold real numbers"),
    ],
)
@pytest.mark.parametrize("cls", [DWTFeatures, TimeDomainFeatures, TDPSDFeatures])
def test_bad_arrays(cls, X, match):
    with pytest.raises(ValueError, match=match):
        cls().fit(X)


@pytest.mark.parametrize("cls", [DWTFeatures, TimeDomainFeatures, TDPSDFeatures])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_values_are_located(cls, bad):
    X = windows(3)
    X[2, 17, 5] = bad
    expected = "X contains NaN or infinity (first at window 2, sample 17, channel 5)"
    with pytest.raises(ValueError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        cls().fit(X)
    f = cls().fit(windows(1))
    with pytest.raises(ValueError, match="X contains NaN or infinity"):
        f.transform(X)
    with pytest.raises(ValueError, match="X contains NaN or infinity"):
        cls().fit_transform(X)


@pytest.mark.parametrize("cls", [DWTFeatures, TDPSDFeatures])
def test_overflow_is_reported(cls):
    X = np.full((1, 500, 2), 1e300)
    X[0, ::2] *= -1
    with pytest.raises(ValueError, match="X has values too large"):
        cls().fit_transform(X)


def test_window_too_short_for_level():
    with pytest.raises(ValueError, match=r"n_samples=87 is too short .*level=3.*>= 88"):
        DWTFeatures().fit(windows(n_samples=87))
    DWTFeatures().fit(windows(n_samples=88))
    with pytest.raises(ValueError, match=r"n_samples=175.*level=4.*>= 176"):
        DWTFeatures(level=4).fit(windows(n_samples=175))


def test_window_too_short_for_ar_order():
    with pytest.raises(ValueError, match=r"ar_order=12 needs bands of at least 25 coefficients"):
        DWTFeatures(ar_order=12).fit(windows(n_samples=100))


@pytest.mark.parametrize("cls", [TimeDomainFeatures, TDPSDFeatures])
def test_td_window_too_short(cls):
    with pytest.raises(ValueError, match="n_samples=2 is too short"):
        cls().fit(windows(n_samples=2))
    assert cls().fit_transform(windows(n_samples=3)).shape[0] == 6


@pytest.mark.parametrize(
    "params, match",
    [
        ({"wavelet": "db66"}, "wavelet must name a discrete PyWavelets wavelet"),
        ({"wavelet": "morl"}, "wavelet must name a discrete"),
        ({"level": 0}, "level must be an integer >= 1"),
        ({"level": 2.5}, "level must be an integer"),
        ({"ar_order": 0}, "ar_order must be an integer >= 1"),
        ({"ar_order": True}, "ar_order must be an integer"),
        ({"ar_intercept": "yes"}, "ar_intercept must be True or False"),
        ({"n_jobs": 0}, "n_jobs must be None or a non-zero integer"),
        ({"n_jobs": "2"}, "n_jobs must be None"),
    ],
)
def test_bad_dwt_params(params, match):
    f = DWTFeatures(**params)  # __init__ only stores: sklearn convention
    with pytest.raises(ValueError, match=match):
        f.fit(windows())


@pytest.mark.parametrize("threshold", [-0.1, np.nan, np.inf, "0.1", None])
def test_bad_threshold(threshold):
    with pytest.raises(ValueError, match="threshold must be a finite number >= 0"):
        TimeDomainFeatures(threshold=threshold).fit(windows())


@pytest.mark.parametrize("power", [0, -0.1, np.nan, np.inf, "0.1", None, True])
def test_bad_tdpsd_power(power):
    with pytest.raises(ValueError, match="power must be a finite number > 0"):
        TDPSDFeatures(power=power).fit(windows())


@pytest.mark.parametrize("power", [5, 1.5, 1e-17])
def test_tdpsd_power_outside_a_compression_is_refused(power):
    with pytest.raises(ValueError, match=r"power must be in \[0.001, 1\]"):
        TDPSDFeatures(power=power).fit(windows())


def test_tdpsd_warns_at_a_scale_where_the_log_floor_dominates():
    with pytest.warns(UserWarning, match="scale the recordings up"):
        TDPSDFeatures().fit_transform(windows() * 1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        TDPSDFeatures().fit_transform(windows() * 1e-4)  # volts: fine


def test_tdpsd_names_channel_major():
    names = TDPSDFeatures().fit(windows(n_channels=2)).get_feature_names_out()
    assert list(names[:7]) == ["ch1_m0", "ch1_m0_m2", "ch1_m0_m4", "ch1_sparseness",
                               "ch1_irregularity", "ch1_wl_ratio", "ch2_m0"]
    assert len(names) == 12


def test_tdpsd_degenerate_channels_give_zero_not_nan():
    """Flat (dead), constant and ramp channels: undefined descriptors are 0, the rest as usual."""
    X = windows(3, 300, 3)
    X[0, :, 1] = 0.0  # dead: m0 = 0
    X[1, :, 2] = 0.25  # constant: zero differences
    X[2, :, 0] = np.arange(300.0) - 150  # ramp: zero second difference, exactly
    f = TDPSDFeatures().fit(X)
    out = f.transform(X).reshape(3, 3, 6)
    assert np.isfinite(out).all() and np.all(np.abs(out) <= 1)
    np.testing.assert_array_equal(out[0, 1], 0.0)
    # constant: the signal side's m2 = m4 = 0 (irregularity 0/0, WL ratio 0/0) and its
    # sparseness 1 (log 0 on both sides, an orientation of 0/0)
    assert np.all(out[1, 2, [3, 4, 5]] == 0.0)
    assert np.all(out[2, 0, [4, 5]] == 0.0)  # ramp: irregularity m2 / 0, WL ratio sum|d1| / 0
    clean = f.transform(windows(3, 300, 3)).reshape(3, 3, 6)
    np.testing.assert_array_equal(out[0, [0, 2]], clean[0, [0, 2]])  # other channels untouched


@pytest.mark.parametrize("cls", [DWTFeatures, TimeDomainFeatures, TDPSDFeatures])
def test_transform_checks_against_fit(cls):
    with pytest.raises(NotFittedError):
        cls().transform(windows())
    f = cls().fit(windows())
    with pytest.raises(ValueError, match="X has n_channels=4, but .* fitted with n_channels=8"):
        f.transform(windows(n_channels=4))
    with pytest.raises(ValueError, match="X has n_samples=400, but .* fitted with n_samples=500"):
        f.transform(windows(n_samples=400))


# --- determinism and degenerate input -------------------------------------------


@pytest.mark.parametrize("cls", [DWTFeatures, TimeDomainFeatures, TDPSDFeatures])
def test_same_seed_same_results_and_threads(cls):
    X = windows(300, seed=7)
    a = cls().fit_transform(X)
    np.testing.assert_array_equal(a, cls().fit_transform(windows(300, seed=7)))
    np.testing.assert_array_equal(a, cls(n_jobs=2).fit_transform(X))


def test_rows_do_not_depend_on_the_batch():
    X = windows(70, seed=3)
    f = DWTFeatures().fit(X)
    np.testing.assert_allclose(f.transform(X)[33:35], f.transform(X[33:35]), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("cls", [DWTFeatures, TimeDomainFeatures, TDPSDFeatures])
@pytest.mark.parametrize("n_channels", [3, 7, 8, 12])
def test_rows_are_exactly_the_single_window_rows(cls, n_channels):
    """The kernels handle up to 64 series side by side, windows split across blocks."""
    X = windows(23, 300, n_channels, seed=4)  # 69 to 276 series
    f = cls().fit(X)
    batch = f.transform(X)
    for i in (0, 9, 10, 21, 22):
        np.testing.assert_array_equal(batch[i], f.transform(X[i : i + 1])[0])


def test_flat_channels_do_not_raise():
    X = windows(2, 300, 3)
    X[0, :, 1] = 0.0  # dead channel
    X[1, :, 2] = 0.25  # saturated / constant channel
    out = DWTFeatures().fit_transform(X).reshape(2, 4, 3, 6)
    assert np.isfinite(out).all()
    np.testing.assert_array_equal(out[0, :, 1], 0.0)  # MAV, SSC and AR of zeros
    np.testing.assert_allclose(out[1, 0, 2, 2:], [0.25 * 2**1.5, 0, 0, 0], atol=1e-9)


def test_blas_thread_limit_is_restored():
    threadpoolctl = pytest.importorskip("threadpoolctl")
    before = [p["num_threads"] for p in threadpoolctl.threadpool_info()]
    DWTFeatures(n_jobs=2).fit_transform(windows(70))
    assert [p["num_threads"] for p in threadpoolctl.threadpool_info()] == before
