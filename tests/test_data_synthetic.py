"""The synthetic default: shape, determinism, plausibility."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from ctxnet.data import SyntheticEMG


@pytest.fixture(scope="module")
def small():
    return SyntheticEMG(n_subjects=3, n_trials=2, trial_seconds=2.0, seed=3)


def test_defaults_match_signalset3_shape():
    source = SyntheticEMG()
    recs = source.selected_entries()[0]
    assert len({e.subject for e in recs}) == 9
    assert {e.force for e in recs} == {"low"}  # the paper evaluates the low force level
    assert source.fs == 2000.0 and len(source.class_names) == 6
    assert len(SyntheticEMG(forces=["low", "med", "high"]).selected_entries()[0]) == 9 * 6 * 3 * 5


def test_windows_shape_and_counts(small):
    windows = small.windows()
    assert windows.X.shape == (3 * 6 * 2 * 4, 1000, 8)
    assert set(windows.counts().values()) == {3 * 2 * 4}


def test_same_seed_same_values_other_seed_differs(small):
    again = SyntheticEMG(n_subjects=3, n_trials=2, trial_seconds=2.0, seed=3).windows()
    np.testing.assert_array_equal(small.windows().X, again.X)
    other = SyntheticEMG(n_subjects=3, n_trials=2, trial_seconds=2.0, seed=4).windows()
    assert not np.allclose(other.X, again.X)


def test_selection_does_not_change_values(small):
    full = small.windows()
    one = SyntheticEMG(n_subjects=3, n_trials=2, trial_seconds=2.0, seed=3,
                       subjects=["A2"], classes=["fine pinch"]).windows()
    expected = full.X[(full.subject == "A2") & (full.y == 2)]
    np.testing.assert_array_equal(one.X, expected)


def test_spectrum_is_band_limited():
    rec = SyntheticEMG(n_subjects=1, n_trials=1, noise=0.0).generate(0, 0, "low", 0)
    freqs, psd = welch(rec[:, 0], fs=2000.0, nperseg=1024)
    in_band = psd[(freqs > 20) & (freqs < 450)].sum()
    assert psd[freqs > 500].sum() < 1e-3 * in_band
    assert 40 < freqs[np.argmax(psd)] < 200  # EMG peaks well below 200 Hz


def test_force_scales_amplitude():
    source = SyntheticEMG(n_subjects=1, n_trials=1)
    rms = {f: np.sqrt(np.mean(source.generate(0, 1, f, 0) ** 2)) for f in ("low", "med", "high")}
    assert rms["low"] < rms["med"] < rms["high"]
    assert rms["high"] > 1.8 * rms["low"]


def test_powerline_adds_50hz():
    clean = SyntheticEMG(n_subjects=1, n_trials=1).generate(0, 0, "low", 0)
    noisy = SyntheticEMG(n_subjects=1, n_trials=1, powerline=0.5).generate(0, 0, "low", 0)
    f, p_clean = welch(clean[:, 0], fs=2000.0, nperseg=2000)
    _, p_noisy = welch(noisy[:, 0], fs=2000.0, nperseg=2000)
    at50 = np.argmin(np.abs(f - 50))
    assert p_noisy[at50] > 5 * p_clean[at50]


def test_signalset_variants_shape():
    from tests.conftest import CONF  # noqa: F401  (configs are checked in test_configs)

    s1 = SyntheticEMG(n_subjects=1, n_trials=100, trial_seconds=1.0, sampling_rate=1000,
                      class_names=[f"c{i}" for i in range(8)], forces=["low"],
                      force_levels=["low"], window_ms=1000).windows()
    assert s1.X.shape == (800, 1000, 8)


@pytest.fixture(scope="module")
def default_features():
    from ctxnet.features import DWTFeatures

    windows = SyntheticEMG().windows()
    return {s: (DWTFeatures().fit_transform(windows.for_subject(s).X), windows.for_subject(s).y)
            for s in windows.subjects}


def test_difficulty_linear_svm_between_075_and_098(default_features):
    from sklearn.model_selection import StratifiedKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    accuracy = {}
    for subject, (F, y) in default_features.items():
        model = make_pipeline(StandardScaler(), SVC(kernel="linear"))
        cv = StratifiedKFold(10, shuffle=True, random_state=0)
        accuracy[subject] = cross_val_score(model, F, y, cv=cv).mean()
    assert all(0.75 <= a <= 0.98 for a in accuracy.values()), accuracy
    # Subject 9 is the clearly harder one, as in the paper.
    assert accuracy["A9"] == min(accuracy.values())
    assert accuracy["A9"] < np.median(list(accuracy.values())) - 0.05


def test_class_pairs_differ_in_confusability(default_features):
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
    from sklearn.model_selection import cross_val_score

    F, y = default_features["A1"]
    pair_accuracy = []
    for a in range(6):
        for b in range(a + 1, 6):
            mask = np.isin(y, [a, b])
            pair_accuracy.append(cross_val_score(LinearDiscriminantAnalysis(), F[mask][:, ::4],
                                                 y[mask], cv=5).mean())
    assert max(pair_accuracy) - min(pair_accuracy) > 0.1
