"""The folder layout for users' own recordings."""

from __future__ import annotations

import numpy as np

from ctxnet.data import FolderDataset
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
