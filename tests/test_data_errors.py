"""Every bad input named in the data-layer issue gives a clear error naming the culprit."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ctxnet.data import (
    AuthorsCSV,
    ContractionIntensity,
    DataError,
    FolderDataset,
    Signalset3,
    SyntheticEMG,
)

MANIFEST = "name: study\nsampling_rate: 1000\nclasses: {rest: Rest, fist: Fist}\n"


def make_folder(root, manifest=MANIFEST):
    (root / "dataset.yaml").write_text(manifest)
    rng = np.random.default_rng(1)
    for subject in ("P1", "P2"):
        for cls in ("rest", "fist"):
            (root / subject / cls).mkdir(parents=True)
            np.save(root / subject / cls / "1.npy", rng.normal(size=(1200, 8)))
    return root


@pytest.mark.parametrize("source", [Signalset3, AuthorsCSV, ContractionIntensity, FolderDataset])
def test_missing_root_says_where_data_comes_from(source, tmp_path):
    with pytest.raises(DataError, match="data.root") as err:
        source(root=None).windows()
    assert "data=synthetic needs no files" in str(err.value)
    with pytest.raises(DataError, match="does not exist"):
        source(root=tmp_path / "nowhere").windows()


def test_no_files_matched(tmp_path):
    with pytest.raises(DataError, match="no files matched"):
        Signalset3(root=tmp_path).windows()
    with pytest.raises(DataError, match="no files matched"):
        ContractionIntensity(root=tmp_path).windows()


def test_malformed_csv_names_the_file(tmp_path):
    (tmp_path / "1").mkdir()
    (tmp_path / "1" / "1.csv").write_text("0,1;0,2\nabc;def\n")
    with pytest.raises(DataError, match=r"1\.csv: malformed or unreadable CSV"):
        AuthorsCSV(root=tmp_path, n_channels=None).windows()


def test_unreadable_mat_names_the_file(tmp_path):
    folder = tmp_path / "A1_Force Exp" / "Th_low"
    folder.mkdir(parents=True)
    (folder / "A1_Th_low_t1.mat").write_bytes(b"not a mat file")
    with pytest.raises(DataError, match=r"A1_Th_low_t1\.mat: malformed or unreadable"):
        Signalset3(root=tmp_path).windows()


def test_channel_counts_differ(tmp_path):
    make_folder(tmp_path)
    np.save(tmp_path / "P2" / "fist" / "1.npy", np.zeros((1200, 6)))
    with pytest.raises(DataError, match="channel counts differ.*6 channels in .*P2/fist/1.npy"):
        FolderDataset(root=tmp_path, n_channels=None).windows()
    with pytest.raises(DataError, match=r"P2/fist/1\.npy: 6 channels, fewer than"):
        FolderDataset(root=tmp_path).windows()


def test_recording_shorter_than_a_window(tmp_path):
    make_folder(tmp_path)
    np.save(tmp_path / "P1" / "rest" / "2.npy", np.zeros((300, 8)))
    with pytest.raises(DataError, match=r"P1/rest/2\.npy: recording of 300 samples is shorter"):
        FolderDataset(root=tmp_path).windows()


def test_nonfinite_samples_error_by_default_and_configurable(tmp_path):
    make_folder(tmp_path)
    bad = np.random.default_rng(0).normal(size=(1200, 8))
    bad[700, 3] = np.nan
    bad[10, 0] = np.inf
    np.save(tmp_path / "P1" / "fist" / "1.npy", bad)
    with pytest.raises(DataError, match=r"P1/fist/1\.npy: 2 NaN or inf samples"):
        FolderDataset(root=tmp_path).windows()
    dropped = FolderDataset(root=tmp_path, nonfinite="drop").windows()
    assert np.isfinite(dropped.X).all() and len(dropped) == 8 - 2
    zeroed = FolderDataset(root=tmp_path, nonfinite="zero").windows()
    assert np.isfinite(zeroed.X).all() and len(zeroed) == 8
    with pytest.raises(DataError, match="data.nonfinite must be one of"):
        FolderDataset(root=tmp_path, nonfinite="ignore")


def test_unknown_class_and_subject():
    with pytest.raises(DataError, match=r"unknown class 'wave' in data.classes; known classes: Th"):
        SyntheticEMG(classes=["wave"]).windows()
    with pytest.raises(DataError, match=r"unknown subject 'A42' in subjects; available: \['A1'"):
        SyntheticEMG(subjects=["A42"]).windows()
    with pytest.raises(DataError, match="selected twice"):
        SyntheticEMG(classes=["Th", "thumb flexion"]).windows()


@pytest.mark.parametrize(
    "manifest, field",
    [
        ("sampling_rate: 1000\nclasses: [rest]\n", "name"),
        ("name: s\nclasses: [rest]\n", "sampling_rate"),
        ("name: s\nsampling_rate: 1000\n", "classes"),
    ],
)
def test_manifest_missing_field(tmp_path, manifest, field):
    make_folder(tmp_path, manifest)
    with pytest.raises(DataError, match=rf"dataset\.yaml: field '{field}' missing"):
        FolderDataset(root=tmp_path).windows()


def test_manifest_wrong_type_and_unlisted_class(tmp_path):
    make_folder(tmp_path, "name: s\nsampling_rate: fast\nclasses: [rest, fist]\n")
    with pytest.raises(DataError, match="field 'sampling_rate' has the wrong type"):
        FolderDataset(root=tmp_path).windows()
    (tmp_path / "dataset.yaml").write_text("name: s\nsampling_rate: 1000\nclasses: [rest]\n")
    with pytest.raises(DataError, match="class directory 'fist' is not listed"):
        FolderDataset(root=tmp_path).windows()


@pytest.mark.parametrize("key, value", [("step_ms", 0), ("step_ms", -50), ("window_ms", 0)])
def test_zero_or_negative_window_lengths_are_refused(key, value):
    with pytest.raises(DataError, match=rf"data.{key}={value}: must be > 0 milliseconds"):
        SyntheticEMG(**{key: value})
    assert SyntheticEMG(step_ms=None).step_ms is None  # null keeps its meaning


@pytest.mark.parametrize("key", ["step_ms", "window_ms"])
def test_a_length_shorter_than_one_sample_is_refused(key):
    """0.2 ms at 2000 Hz rounds to 0 samples: the step used to become the window length
    (non-overlapping windows) without a word."""
    source = SyntheticEMG(n_subjects=1, n_trials=1, trial_seconds=1, **{key: 0.2})
    with pytest.raises(DataError, match=rf"data.{key}=0.2 is 0 samples at 2000 Hz; give at "
                                        r"least one sample \(0.5 ms\)"):
        source.windows()
    windows = SyntheticEMG(n_subjects=1, n_trials=1, trial_seconds=1, window_ms=100,
                           step_ms=0.5).windows()  # one sample: windows start every sample
    assert list(windows.start[:3]) == [0, 1, 2]


@pytest.mark.parametrize("subjects", [[], "A1"])
def test_an_empty_or_bare_subject_selection_is_named(subjects):
    with pytest.raises(DataError, match=re.escape(f"subjects={subjects!r}: name the subjects "
                                                  "as a non-empty list")):
        SyntheticEMG(subjects=subjects)


def test_a_transposed_recording_is_said_to_look_transposed(tmp_path):
    make_folder(tmp_path)
    np.save(tmp_path / "P1" / "rest" / "2.npy", np.zeros((8, 3000)))
    with pytest.raises(DataError, match=r"P1/rest/2\.npy: 8 rows x 3000 columns; recordings "
                                        r"are samples x channels, is this one transposed\?"):
        FolderDataset(root=tmp_path).windows()


def test_channel_names_must_name_every_column(tmp_path):
    make_folder(tmp_path, MANIFEST + "channels: [a, b, c, d]\n")
    with pytest.raises(DataError, match=r"1\.npy: 8 columns, but the dataset names 4 channels "
                                        r"\['a', 'b', 'c', 'd'\]: give one name per column"):
        FolderDataset(root=tmp_path).windows()
    eight = tmp_path / "eight"
    eight.mkdir()
    names = ", ".join(f"ch{k}" for k in range(8))
    make_folder(eight, MANIFEST + f"channels: [{names}]\n")
    assert FolderDataset(root=eight).windows().channel_names == [f"ch{k}" for k in range(8)]


def test_hidden_folders_of_an_authors_csv_root_are_no_classes(tmp_path):
    for label in ("1", "2", ".ipynb_checkpoints"):
        (tmp_path / label).mkdir()
        np.savetxt(tmp_path / label / "1.csv", np.ones((50, 2)), delimiter=";")
    assert [code for code, _ in AuthorsCSV(root=tmp_path).class_catalogue()] == ["1", "2"]
