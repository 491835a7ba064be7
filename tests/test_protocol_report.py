"""The paper's tables: per subject, then average ranks saying how many subjects each row covers."""

from __future__ import annotations

import numpy as np
import pandas as pd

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
