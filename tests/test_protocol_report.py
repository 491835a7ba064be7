"""The paper's tables: per subject, then average ranks saying how many subjects each row covers."""

from __future__ import annotations

from pathlib import Path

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
    with pytest.raises(ValueError, match="a paired value is NaN"):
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


def test_the_better_method_is_the_one_the_signed_ranks_favour_not_the_mean():
    """19 subjects a little ahead, one far behind: the test is significant for OCtx, whose
    mean is lower; the mark used to go to Plain, against the rank column beside it."""
    from ctxnet.protocol.report import rank_cells
    from ctxnet.protocol.stats import pairwise_tests

    plain = np.array([0.50] * 19 + [1.0])
    octx = np.array([0.51] * 19 + [0.0])
    assert octx.mean() < plain.mean()
    tests = pairwise_tests({"plain": plain, "octx": octx})
    assert tests.significant.item() and tests.better.item() == "octx"
    rows = [dict(subject=f"S{i}", classifier="knn", criterion=crit, method=m, mean=v[i],
                 std=0.0, marks="-")
            for i in range(20) for m, v in (("plain", plain), ("octx", octx))
            for crit in ("sqcov", "zo")]
    ranks = rank_cells(pd.DataFrame(rows), ["plain", "octx"]).query("criterion == 'sqcov'")
    assert ranks.set_index("method").marks.to_dict() == {"plain": "-", "octx": "1"}
    assert ranks.set_index("method")["rank"].to_dict() == {"plain": 1.05, "octx": 1.95}


def test_a_block_whose_methods_share_no_fold_is_named_and_an_empty_report_refused():
    frame = results({"nb": ["A1", "A2"]})
    shards = frame[~((frame.subject == "A1") & ((frame.method == "plain") == (frame.fold == 0)))]
    with pytest.warns(UserWarning, match=r"subject A1, classifier nb: its methods share no "
                                         r"fold \(plain: \[1, 2\]; octx: \[0\]\)"):
        md, _, _ = render_tables(shards, ["plain", "octx"], dataset="d")
    assert "subject A2" in md and "subject A1" not in md
    assert "Average ranks over 1 subject(s)" in md
    with pytest.warns(UserWarning), pytest.raises(ValueError, match="no .subject, classifier. "
                                                                   "block of d has a fold"):
        render_tables(shards[shards.subject == "A1"], ["plain", "octx"], dataset="d")


def test_captions_name_the_validation_and_ranks_have_the_papers_three_decimals():
    md, tex, ranks = render_tables(results({"nb": ["A1", "A2"]}), ["plain", "octx"],
                                   dataset="d", validation="repetition-wise CV")
    captions = [line for line in md.splitlines() if line.startswith("**") and "of d" in line
                or "subject A" in line and line.startswith("**")]
    assert len(captions) == 3 and all("d" in c and "repetition-wise CV" in c for c in captions)
    assert tex.count(r"\caption{") == tex.count("repetition-wise CV") == 3
    rank = ranks[(ranks.classifier == "nb") & (ranks.method == "octx")]["rank"].iloc[0]
    assert f"{rank:.3f}<sub>" in md


def test_an_interrupted_plot_leaves_the_old_file_not_a_truncated_one(tmp_path):
    """savefig writes as it renders: an interrupt left a PNG without its end."""
    from ctxnet.data import save_png

    class Interrupted:
        def savefig(self, path, **kwargs):
            Path(path).write_bytes(b"\x89PNG partial")
            raise KeyboardInterrupt

    path = tmp_path / "scores.png"
    path.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        save_png(Interrupted(), path)
    assert path.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == [
        "scores.png"]


def test_a_refused_report_leaves_the_folders_outputs_as_they_were(tmp_path):
    """results.csv was replaced before the tables refused the cells, beside stale tables."""
    from ctxnet.boxes import BoxStructure
    from ctxnet.protocol import ProtocolConfig
    from ctxnet.protocol.experiment import write_outputs
    from tests.conftest import CONF

    (tmp_path / "results.csv").write_text("old")
    frame = results({"nb": ["A1"]})
    frame = frame[(frame.method == "plain") == (frame.fold == 0)]  # no fold shared
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    with pytest.warns(UserWarning), pytest.raises(ValueError, match="no .subject, classifier"):
        write_outputs(frame, structure, ["plain", "octx"], tmp_path, "holm", 0.05, "d",
                      ProtocolConfig())
    assert (tmp_path / "results.csv").read_text() == "old"
