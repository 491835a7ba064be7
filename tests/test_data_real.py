"""The real datasets in ../shared/data load with the documented counts."""

from __future__ import annotations

import numpy as np
import pytest

from ctxnet.data import AuthorsCSV, ContractionIntensity


@pytest.fixture(scope="module")
def contraction(contraction_root):
    return ContractionIntensity(root=contraction_root)


def test_contraction_intensity_recordings(contraction):
    recs, labels, names = contraction.recordings()
    assert len(recs) == 10 * 7 * 3 * 4
    assert names[0] == "No Movement" and names[-1] == "Hand Open" and len(names) == 7
    assert {r.subject for r in recs} == {f"S{i}" for i in range(1, 11)}
    assert {r.force for r in recs} == {"Light", "Medium", "Hard"}
    assert {r.trial for r in recs} == {"1", "2", "3", "4"}
    assert {r.n_channels for r in recs} == {8}
    assert {r.fs for r in recs} == {1000.0}
    assert sorted(set(labels)) == list(range(7))


def test_contraction_intensity_windows_per_subject(contraction, contraction_root):
    windows = contraction.windows()
    assert windows.X.shape[1:] == (500, 8)
    for subject in windows.subjects:
        files = sorted((contraction_root / subject).glob(f"{subject}_*_C*_R*.csv"))
        # The expected count from the raw files: rows per file, floor(rows / 500).
        expected = sum(sum(1 for line in f.open() if line.strip()) // 500 for f in files)
        got = len(windows.for_subject(subject))
        assert got == expected
        assert 450 <= got <= 560


def test_contraction_intensity_active_classes_by_code(contraction_root):
    source = ContractionIntensity(root=contraction_root, classes=[2, 3, 4, 5, 6, 7],
                                  subjects=["S2"])
    windows = source.windows()
    assert windows.class_names[0] == "Wrist Flexion"
    assert set(np.unique(windows.y)) == set(range(6))
    assert windows.subjects == ["S2"]
    # The first window of class 0 is the first 500 rows of S2_Hard_C2_R1 (files sort by name).
    raw = np.loadtxt(contraction_root / "S2" / "S2_Hard_C2_R1.csv", delimiter=",")
    np.testing.assert_allclose(windows.X[windows.y == 0][0], raw[:500])


def test_contraction_intensity_force_selection(contraction_root):
    light = ContractionIntensity(root=contraction_root, forces=["Light"], subjects=[1]).windows()
    assert set(light.force) == {"Light"} and light.subjects == ["S1"]


def test_authors_csv_sample(authors_root):
    windows = AuthorsCSV(root=authors_root, n_channels=None).windows()
    assert windows.fs == 1001.0
    assert windows.X.shape == (92, 1000, 4)
    assert windows.counts() == {"1": 46, "2": 46}
    # Decimal commas parsed: the first value of 1/1.csv.
    first = (authors_root / "1" / "1.csv").read_text().splitlines()[0].split(";")[0]
    assert windows.X[0, 0, 0] == pytest.approx(float(first.replace(",", ".")))


def test_authors_csv_excludes_rejected(authors_root):
    windows = AuthorsCSV(root=authors_root, n_channels=None).windows()
    rejected = sorted((authors_root / "rejected").rglob("*.csv"))
    assert rejected, "the sample ships rejected windows"
    for path in rejected:
        raw = np.loadtxt(path, delimiter=";", converters=lambda s: float(s.replace(",", ".")))
        assert not any(np.array_equal(raw, w) for w in windows.X)
