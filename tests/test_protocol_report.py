"""The paper's tables: per subject, then average ranks saying how many subjects each row covers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from ctxnet.protocol.report import render_tables


def results(cover: dict[str, list[str]]) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = [dict(dataset="d", subject=s, classifier=c, method=m, fold=f, sqcov=rng.random(),
                 zo=rng.random())
            for c, subjects in cover.items() for s in subjects for m in ("plain", "octx")
            for f in range(3)]
    return pd.DataFrame(rows)


def test_each_rank_row_says_how_many_subjects_it_covers():
    frame = results({"nb": ["A1", "A2", "A3"], "svl": ["A1", "A2"]})
    md, tex, ranks = render_tables(frame, ["plain", "octx"], dataset="d")
    rank_table = md.split("**Average ranks over 3 subject(s) of d")[1]
    lines = [line for line in rank_table.splitlines() if line.startswith("| ")]
    assert lines[1].endswith("| subjects |")
    assert lines[2].startswith("| NB |") and lines[2].endswith("| 3 |")
    assert lines[3].startswith("| SVL |") and lines[3].endswith("| 2 |")
    assert lines[4].startswith("| All |") and lines[4].endswith("| 3 (5 blocks) |")
    # every markdown row of the rank table has as many cells as its header
    widths = {line.count("|") for line in rank_table.splitlines() if line.startswith("|")}
    assert len(widths) == 1
    assert r"& 2 OCtx & subjects \\" in tex and r"& 3 (5 blocks) \\" in tex
    assert set(ranks.n_subjects[ranks.classifier == "svl"]) == {2}


def test_scores_that_are_multiples_of_one_over_k_tie_as_their_counts_do():
    from scipy.stats import wilcoxon

    from ctxnet.protocol.stats import block_ranks, wilcoxon_p

    a = np.array([80, 79, 78, 77, 76, 75, 80, 79, 78, 70])
    b = np.array([79, 78, 79, 76, 77, 74, 78, 76, 75, 60])
    exact = wilcoxon(a - b, zero_method="wilcox").pvalue  # on the integer counts
    assert wilcoxon_p(a / 80, b / 80) == pytest.approx(exact, rel=1e-12)
    plain = np.array([77, 77, 79, 80, 74, 75, 79, 80, 75, 76]) / 80
    means = pd.DataFrame({"plain": [plain.mean()], "rctx": [plain[::-1].mean()],
                          "octx": [1.0]})
    assert block_ranks(means).iloc[0].tolist() == [1.5, 1.5, 3.0]
    with pytest.raises(ValueError, match="paired values hold NaN"):
        wilcoxon_p(np.array([0.5, np.nan]), np.array([0.4, 0.3]))


def test_a_block_missing_a_method_is_left_out_of_the_ranks_and_their_counts():
    frame = results({"nb": ["A1", "A2", "A3"], "svl": ["A1", "A2", "A3"]})
    frame = frame[~((frame.subject == "A1") & (frame.classifier == "svl")
                    & (frame.method == "octx"))]
    _, _, ranks = render_tables(frame, ["plain", "octx"], dataset="d")
    svl = ranks[(ranks.classifier == "svl") & (ranks.criterion == "sqcov")]
    assert set(svl.n_blocks) == {2} and set(svl.n_subjects) == {2}
    assert svl["rank"].sum() == pytest.approx(3.0)  # ranks 1 and 2 in every block used
    pooled = ranks[(ranks.classifier == "all") & (ranks.criterion == "sqcov")]
    assert set(pooled.n_blocks) == {5} and pooled["rank"].sum() == pytest.approx(3.0)


def test_latex_tables_escape_the_dataset_and_classifier_names():
    frame = results({"my_clf": ["A1", "A2"]})
    _, tex, _ = render_tables(frame, ["plain", "octx"], dataset="contraction_intensity")
    assert r"\caption{Classification quality for contraction\_intensity subject A1" in tex
    assert "\nmy\\_clf & $" in tex and "contraction_intensity" not in tex


def test_marks_and_ranks_keep_the_headers_numbering_when_a_classifier_lacks_a_method():
    from ctxnet.protocol.report import rank_cells, subject_cells

    rng = np.random.default_rng(1)
    rows = [dict(dataset="d", subject=f"S{s}", classifier=c, method=m, fold=f,
                 sqcov=(0.9 if m == "octx" else 0.5) + 0.01 * rng.random(), zo=rng.random())
            for s in range(8) for c in ("nb", "svl") for m in ("plain", "rctx", "octx")
            for f in range(8) if not (c == "svl" and m == "plain")]
    cells = subject_cells(pd.DataFrame(rows), ["plain", "rctx", "octx"])
    svl = cells[(cells.classifier == "svl") & (cells.criterion == "sqcov")
                & (cells.method == "octx")]
    assert set(svl.marks) == {"2"}  # better than 2 RCtx, not "1" (Plain, absent)
    ranks = rank_cells(cells, ["plain", "rctx", "octx"])
    assert set(ranks.classifier) == {"nb", "all"}  # svl lacks Plain: no rank row of its own
    assert set(ranks[ranks.classifier == "all"].n_blocks) == {8}
