"""The signalset-3 loader on fixtures written in the original .mat layout."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from ctxnet.data import DataError, Signalset3, SyntheticEMG

CODES = ["Th", "Ind", "ThInd", "ThIndMid", "LRMI", "Ball"]


def write_trial(root, subject, code, force, k, array):
    folder = root / f"{subject}_Force Exp" / f"{code}_{force}"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{subject}_{code}_{force}_t{k}.mat"
    scipy.io.savemat(path, {f"t{k}": array})
    return path


@pytest.fixture
def signalset3_root(tmp_path):
    """A1: 12 channels, 5 trials; A2: 8 channels, only 3 trials; both with a med level."""
    rng = np.random.default_rng(0)
    for subject, n_ch, n_trials in (("A1", 12, 5), ("A2", 8, 3)):
        for code in CODES:
            for force in ("low", "med"):
                for k in range(1, n_trials + 1):
                    write_trial(tmp_path, subject, code, force, k, rng.normal(size=(2300, n_ch)))
    return tmp_path


def test_layout_loads_with_defaults(signalset3_root):
    recs, labels, names = Signalset3(root=signalset3_root).recordings()
    assert names == ["thumb flexion", "index flexion", "fine pinch", "tripod grip",
                     "hook grip", "spherical grip"]
    assert {r.force for r in recs} == {"low"}
    assert {r.n_channels for r in recs} == {8}  # 12-channel files cut to the first 8
    assert {r.fs for r in recs} == {2000.0}
    trials = {s: {r.trial for r in recs if r.subject == s} for s in ("A1", "A2")}
    assert trials == {"A1": {"1", "2", "3", "4", "5"}, "A2": {"1", "2", "3"}}
    assert len(recs) == 6 * 5 + 6 * 3


def test_first_eight_channels_kept(signalset3_root):
    path = signalset3_root / "A1_Force Exp" / "Th_low" / "A1_Th_low_t2.mat"
    full = scipy.io.loadmat(path)["t2"]
    windows = Signalset3(root=signalset3_root, subjects=["A1"], classes=["Th"]).windows()
    # 2300 samples at 2000 Hz -> two 500 ms windows per trial, the tail dropped.
    assert windows.X.shape == (10, 1000, 8)
    np.testing.assert_array_equal(windows.X[2], full[:1000, :8])


def test_force_and_class_selection(signalset3_root):
    source = Signalset3(root=signalset3_root, forces=["med"], classes=["Ball", "thumb flexion"])
    windows = source.windows()
    assert windows.class_names == ["spherical grip", "thumb flexion"]
    assert set(windows.force) == {"med"}


def test_unknown_force_level(signalset3_root):
    with pytest.raises(DataError, match="unknown force level 'high'"):
        Signalset3(root=signalset3_root, forces=["high"]).recordings()


def test_missing_variable(signalset3_root):
    path = signalset3_root / "A2_Force Exp" / "Th_low" / "A2_Th_low_t1.mat"
    scipy.io.savemat(path, {"data": np.zeros((3000, 8))})
    with pytest.raises(DataError, match=r"A2_Th_low_t1\.mat: variable 't1' missing"):
        Signalset3(root=signalset3_root).recordings()


def test_synthetic_writes_signalset3_layout(tmp_path):
    synthetic = SyntheticEMG(n_subjects=2, n_trials=3, trial_seconds=1.0, force_levels=["low"])
    paths = synthetic.write_signalset3(tmp_path)
    assert len(paths) == 2 * 6 * 3
    assert (tmp_path / "A2_Force Exp" / "ThIndMid_low" / "A2_ThIndMid_low_t3.mat").exists()
    reread = Signalset3(root=tmp_path).windows()
    original = synthetic.windows()
    np.testing.assert_allclose(reread.X, original.X)
    np.testing.assert_array_equal(reread.y, original.y)


def test_mat_files_that_fit_no_name_are_said_and_a_copied_folder_is_refused(signalset3_root):
    """A capitalised extension or a copied folder used to be left out (or read twice)
    without a word."""
    import shutil

    path = signalset3_root / "A1_Force Exp" / f"{CODES[0]}_low" / f"A1_{CODES[0]}_low_t5.mat"
    path.rename(path.with_suffix(".MAT"))
    with pytest.warns(UserWarning, match=r"1 .mat file\(s\) under .* do not match .* left out: "
                                         r"\['A1_Force Exp/.*_low/A1_.*_low_t5.MAT'\]"):
        recs, _, _ = Signalset3(root=signalset3_root).recordings()
    assert len(recs) == 6 * 5 + 6 * 3 - 1
    folder = signalset3_root / "A1_Force Exp" / f"{CODES[1]}_low"
    shutil.copytree(folder, folder.with_name(f"{CODES[1]}_low - Copy"))
    with pytest.raises(DataError, match=r"are both subject A1, class .* trial 1; keep one"):
        Signalset3(root=signalset3_root).recordings()
