"""The folder layout for users' own recordings."""

from __future__ import annotations

import numpy as np
import pytest

from ctxnet.boxes import BoxStructure
from ctxnet.data import FolderDataset, SyntheticEMG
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
