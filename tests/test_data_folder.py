"""The folder layout for users' own recordings."""

from __future__ import annotations

import numpy as np
import pytest

from ctxnet.boxes import BoxStructure
from ctxnet.data import DataError, FolderDataset, SyntheticEMG
from ctxnet.protocol import check_classes
from tests.conftest import CONF
from tests.test_data_errors import make_folder


def test_folder_dataset_loads_in_manifest_order(tmp_path):
    make_folder(tmp_path)
    np.savetxt(tmp_path / "P2" / "rest" / "2.csv", np.ones((1000, 8)), delimiter=",")
    source = FolderDataset(root=tmp_path)
    windows = source.windows()
    assert source.name == "study" and windows.fs == 1000.0
    assert windows.class_names == ["Rest", "Fist"]
    assert windows.subjects == ["P1", "P2"]
    # 1200 samples -> 2 windows of 500; the csv trial of 1000 samples -> 2 more.
    assert windows.counts() == {"Rest": 6, "Fist": 4}
    csv_windows = windows.X[windows.trial == "P2/rest/None/2"]
    np.testing.assert_array_equal(csv_windows, np.ones((2, 500, 8)))


def test_folder_dataset_class_selection_by_directory(tmp_path):
    make_folder(tmp_path)
    windows = FolderDataset(root=tmp_path, classes=["fist"], subjects=["P2"]).windows()
    assert windows.class_names == ["Fist"] and len(windows) == 2


def test_hidden_folders_and_files_are_not_data(tmp_path):
    make_folder(tmp_path)
    for hidden in (tmp_path / ".ipynb_checkpoints", tmp_path / "P1" / ".ipynb_checkpoints",
                   tmp_path / "P1" / "rest" / ".cache"):
        hidden.mkdir()
        np.save(hidden / "1.npy", np.zeros((1200, 8)))
    np.save(tmp_path / "P1" / "rest" / ".1-checkpoint.npy", np.zeros((1200, 8)))
    windows = FolderDataset(root=tmp_path).windows()
    assert windows.subjects == ["P1", "P2"] and windows.counts() == {"Rest": 4, "Fist": 4}


def test_an_empty_class_folder_and_a_missing_class_are_said(tmp_path):
    make_folder(tmp_path)
    (tmp_path / "P2" / "fist" / "1.npy").unlink()  # an empty class folder
    with pytest.warns(UserWarning) as caught:
        windows = FolderDataset(root=tmp_path).windows()
    said = [str(w.message) for w in caught]
    assert any(f"{tmp_path / 'P2' / 'fist'}: no .npy or .csv file; subject P2 has no "
               "recording of class 'fist'" in m for m in said), said
    assert any("dataset 'study': subject P2 has no window of class 'Fist'" in m for m in said)
    assert windows.missing_classes() == {"P2": ["Fist"]}


def test_the_protocol_refuses_a_subject_lacking_a_class_naming_both():
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    windows = SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2).windows()
    check_classes(windows, structure)  # complete: accepted
    lacking = windows.subset(~((windows.subject == "A2") & (windows.y == 3)))
    with pytest.raises(ValueError, match=rf"subject A2 has no window of class "
                                         rf"'{windows.class_names[3]}'; the protocol needs "
                                         r"every class of every subject"):
        check_classes(lacking, structure)


def test_the_structures_classes_in_another_order_are_refused():
    import dataclasses

    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    windows = SyntheticEMG(n_subjects=1, n_trials=1, trial_seconds=1).windows()
    swapped = dataclasses.replace(windows, class_names=[*windows.class_names[::-1]])
    with pytest.raises(ValueError, match=r"has the classes of structure 'signalset3' in another "
                                         r"order, \['spherical grip', .*give data.classes"):
        check_classes(swapped, structure)


CSV_ODDITIES = {  # what users' own CSVs hold, and how each is answered
    "index column": ("0,1.5,2.5\n1,1.5,2.5\n2,1.5,2.5\n3,1.5,2.5\n", "the first column is the row "
                                                                     "numbers"),
    "header row": ("0,1,2\n1.5,2.5,3.5\n1.5,2.5,3.5\n", "the first row is the column numbers"),
    "trailing delimiter": ("1.5,2.5,\n1.5,2.5,\n", "an empty field"),
    "short row": ("1.5,2.5\n1.5\n", "an empty field")}


@pytest.mark.parametrize("oddity", CSV_ODDITIES)
def test_a_csv_that_would_shift_or_add_a_channel_is_refused(tmp_path, oddity):
    """Read as NaN, an empty field became a channel of its own (nonfinite=zero) or
    vanished with its windows (drop); a header or index of numbers loaded as a sample and
    as a channel."""
    from ctxnet.data.io import read_csv_matrix

    text, message = CSV_ODDITIES[oddity]
    (tmp_path / "x.csv").write_text(text)
    with pytest.raises(DataError, match=message):
        read_csv_matrix(tmp_path / "x.csv")
    (tmp_path / "y.csv").write_text("nan,inf\n1.5,-inf\n2.5,3.5\n")  # written-out samples
    assert np.isnan(read_csv_matrix(tmp_path / "y.csv")[0, 0])
    (tmp_path / "z.csv").write_text("0,1\n3,-2\n5,7\n")  # integer samples of two channels
    assert read_csv_matrix(tmp_path / "z.csv")[0].tolist() == [0.0, 1.0]


def test_files_that_used_to_be_left_out_or_read_twice_are_named(tmp_path):
    make_folder(tmp_path)
    np.savetxt(tmp_path / "P1" / "fist" / "2.CSV", np.ones((1000, 8)), delimiter=",")
    windows = FolderDataset(root=tmp_path).windows()
    assert "P1/fist/None/2" in set(windows.trial)  # an upper-case extension is read
    np.save(tmp_path / "P1" / "fist" / "2.npy", np.ones((1000, 8)))  # trial 2 twice
    with pytest.raises(DataError, match=r"2.CSV and .*2.npy are both subject P1, class 'Fist'"):
        FolderDataset(root=tmp_path).windows()
    (tmp_path / "P1" / "fist" / "2.npy").unlink()
    np.save(tmp_path / "P2" / "rest_3.npy", np.ones((1000, 8)))  # outside a class folder
    with pytest.raises(DataError, match=r"P2: \['rest_3.npy'\] lie directly in the subject"):
        FolderDataset(root=tmp_path).windows()


def test_nonfinite_drop_says_which_subjects_it_empties(tmp_path):
    make_folder(tmp_path)
    for cls in ("rest", "fist"):
        np.save(tmp_path / "P2" / cls / "1.npy", np.full((1200, 8), np.nan))
    with pytest.warns(UserWarning, match=r"data.nonfinite=drop leaves subject\(s\) \['P2'\]"):
        windows = FolderDataset(root=tmp_path, nonfinite="drop").windows()
    assert windows.subjects == ["P1"]
    with pytest.raises(DataError, match="data.nonfinite=drop leaves no window"):
        FolderDataset(root=tmp_path, nonfinite="drop", subjects=["P2"]).windows()


@pytest.mark.parametrize("manifest, message", [
    ("name: s\nsampling_rate: .inf\nclasses: [rest]\n", "must be a finite positive number"),
    ("name: s\nsampling_rate: .nan\nclasses: [rest]\n", "must be a finite positive number"),
    ("name: s\nsampling_rate: 1000\nclasses: {rest: }\n", "'rest' has no name")])
def test_a_manifest_value_that_cannot_be_right_is_refused(tmp_path, manifest, message):
    (tmp_path / "dataset.yaml").write_text(manifest)
    (tmp_path / "P1" / "rest").mkdir(parents=True)
    np.save(tmp_path / "P1" / "rest" / "1.npy", np.ones((1200, 8)))
    with pytest.raises(DataError, match=message):
        FolderDataset(root=tmp_path).windows()
    with pytest.raises(DataError, match="data.n_channels must be a positive int"):
        FolderDataset(root=tmp_path, n_channels=2.7)


def test_the_authors_windowed_format_refuses_repetition_wise_validation(tmp_path):
    """Its files are numbered within their class (window k), not by repetition: grouping
    by them made a meaningless repetition-wise validation."""
    from ctxnet.data import AuthorsCSV

    (tmp_path / "a").mkdir()
    (tmp_path / "sample_rate.txt").write_text("0")
    source = AuthorsCSV(root=tmp_path)
    source.check_validation("windows")
    with pytest.raises(DataError, match="protocol.cv=repetitions cannot group its windows"):
        source.check_validation("repetitions")
    with pytest.raises(DataError, match="the sampling rate must be a positive number"):
        _ = source.fs
    FolderDataset(root=tmp_path).check_validation("repetitions")  # a folder has them
