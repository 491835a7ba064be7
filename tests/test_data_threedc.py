"""The 3DC loader: its upstream layout, repetitions 1-8, and clear errors on bad files."""

from __future__ import annotations

import numpy as np
import pytest

from ctxnet.data import DataError, ThreeDC
from tests.conftest import shared_path

ACTIVE = [2, 4, 6, 5, 9, 8]  # flexion, extension, pronation, supination, chuck, open hand


def write_participant(root, p, classes=range(11), reps=4, samples=1200, columns=10, seed=0):
    rng = np.random.default_rng(seed + p)
    for split in ("train", "test"):
        folder = root / f"Participant{p}" / split / "EMG"
        folder.mkdir(parents=True)
        for rep in range(reps):
            for c in classes:
                data = rng.integers(-500, 500, (samples, columns))
                np.savetxt(folder / f"3dc_EMG_gesture_{rep}_{c}.txt", data, fmt="%d",
                           delimiter=",")
    (root / f"Participant{p}" / "train" / "IMU").mkdir()  # ignored


def test_layout_repetitions_and_class_codes(tmp_path):
    write_participant(tmp_path, 1)
    write_participant(tmp_path, 2)
    windows = ThreeDC(root=tmp_path, classes=ACTIVE, subjects=[2]).windows()
    assert windows.subjects == ["P2"] and windows.X.shape[1:] == (500, 10)
    assert windows.class_names == ["Wrist Flexion", "Wrist Extension", "Pronation",
                                   "Supination", "Chuck Grip", "Open Hand"]
    assert sorted(set(windows.repetition), key=int) == [str(r) for r in range(1, 9)]
    # Two windows of 500 ms per 1.2 s recording, 8 repetitions, 6 classes.
    assert np.bincount(windows.y).tolist() == [16] * 6
    names = ThreeDC(root=tmp_path, classes=["pinch grip", 0]).windows().class_names
    assert names == ["Pinch Grip", "No Motion"]


def test_missing_participant_folder(tmp_path):
    with pytest.raises(DataError, match=r"no Participant<p> folder under"):
        ThreeDC(root=tmp_path).windows()
    write_participant(tmp_path, 1, classes=[2])
    with pytest.raises(DataError, match=r"unknown subject 'P7'.*available: \['P1'\]"):
        ThreeDC(root=tmp_path, subjects=["P7"], classes=[2]).windows()


def test_wrong_column_count_names_the_file(tmp_path):
    write_participant(tmp_path, 1, classes=[2, 4], columns=8)
    with pytest.raises(DataError, match=r"3dc_EMG_gesture_0_2\.txt: 8 columns, but 3DC"):
        ThreeDC(root=tmp_path, classes=[2, 4]).windows()


def test_a_class_missing_for_a_participant(tmp_path):
    write_participant(tmp_path, 1, classes=[2, 4])
    write_participant(tmp_path, 2, classes=[2])
    with pytest.raises(DataError, match=r"participant P2 has no recording of class\(es\) "
                                        r"\['Wrist Extension'\]"):
        ThreeDC(root=tmp_path, classes=[2, 4]).windows()


def test_a_non_numeric_row_names_the_file(tmp_path):
    write_participant(tmp_path, 1, classes=[2])
    path = tmp_path / "Participant1" / "test" / "EMG" / "3dc_EMG_gesture_1_2.txt"
    lines = path.read_text().splitlines()
    lines[5] = "1,2,x,4,5,6,7,8,9,10"
    path.write_text("\n".join(lines))
    with pytest.raises(DataError, match=r"3dc_EMG_gesture_1_2\.txt: malformed"):
        ThreeDC(root=tmp_path, classes=[2]).windows()


def test_a_recording_shorter_than_a_window_is_left_out_with_a_warning(tmp_path):
    write_participant(tmp_path, 1, classes=[2, 4])
    short = tmp_path / "Participant1" / "train" / "EMG" / "3dc_EMG_gesture_3_4.txt"
    np.savetxt(short, np.ones((300, 10)), fmt="%d", delimiter=",")
    with pytest.warns(UserWarning, match=r"3dc_EMG_gesture_3_4\.txt: 300 samples"):
        windows = ThreeDC(root=tmp_path, classes=[2, 4]).windows()
    assert "4" not in set(windows.repetition[windows.y == 1])


def test_real_3dc_participants():
    root = shared_path("3dc")
    windows = ThreeDC(root=root, classes=ACTIVE, subjects=["P3", 14]).windows()
    assert windows.subjects == ["P3", "P14"] and windows.X.shape[2] == 10
    part = windows.for_subject("P14")
    counts = np.bincount(part.y)
    assert counts.min() >= 70 and counts.max() <= 90  # about 8 repetitions x 10 windows
    assert len(set(part.repetition)) == 8
