"""ZO and SqCov on hand-made sequences, and the statistics helpers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ctxnet.criteria import zo_sqcov
from ctxnet.protocol import block_ranks, pairwise_tests, significance_marks
from ctxnet.protocol.stats import holm


def test_hand_made_sequences():
    sequences = [
        [True, True, True, True],  # perfect: ZO 1, SqCov 1
        [True, False, True, True],  # first error at l=2 of L=4: SqCov 1/4
        [False, True],  # first error at l=1: SqCov 0
        [True, True, True, True, True, False],  # l=6, L=6: 5/6
    ]
    zo, sq = zo_sqcov(sequences)
    assert zo == pytest.approx(1 / 4)
    assert sq == pytest.approx((1 + 1 / 4 + 0 + 5 / 6) / 4)


def test_errors_after_the_first_do_not_matter():
    assert zo_sqcov([[True, False, False]]) == zo_sqcov([[True, False, True]])


def test_empty_sequence_rejected():
    with pytest.raises(ValueError, match="at least one object"):
        zo_sqcov([[True], []])


@given(st.lists(st.lists(st.booleans(), min_size=1, max_size=12), min_size=1, max_size=20))
def test_matches_the_paper_formula(sequences):
    expected_sq, expected_zo = [], []
    for seq in sequences:
        errors = [i for i, ok in enumerate(seq, start=1) if not ok]
        expected_zo.append(0.0 if errors else 1.0)
        expected_sq.append((errors[0] - 1) / len(seq) if errors else 1.0)
    zo, sq = zo_sqcov(sequences)
    assert zo == pytest.approx(np.mean(expected_zo))
    assert sq == pytest.approx(np.mean(expected_sq))
    assert 0.0 <= zo <= sq <= 1.0


def test_pairwise_tests_and_marks():
    rng = np.random.default_rng(0)
    base = rng.uniform(0.5, 0.6, 10)
    values = {"plain": base, "rctx": base + 0.1 + rng.uniform(0, 0.01, 10), "octx": base + 0.2}
    tests = pairwise_tests(values)
    assert len(tests) == 3 and tests["significant"].all()
    # Holm: adjusted p-values never below the raw ones.
    assert (tests["p_adj"] >= tests["p"] - 1e-15).all()
    marks = significance_marks(["plain", "rctx", "octx"], tests)
    assert marks == {"plain": "-", "rctx": "1", "octx": "1,2"}


# p-values of a few pairwise tests, ties, zeros and ones among them (a grid, so ties occur)
P_VALUES = st.lists(st.sampled_from([0.0, 1e-4, 0.001, 0.01, 0.0125, 0.016, 0.02, 0.025, 0.04,
                                     0.05, 0.3, 0.5, 1.0]) | st.floats(0, 1), min_size=1,
                    max_size=15)


@given(P_VALUES, st.sampled_from([0.01, 0.05, 0.1]))
def test_holm_is_statsmodels_holm(p, alpha):
    """The step-down computed here gives statsmodels' rejections and adjusted values."""
    import gc

    from statsmodels.stats.multitest import multipletests

    reject, adjusted = holm(np.array(p), alpha)
    gc.freeze()  # statsmodels' Holm collects garbage: over the unfrozen objects only, quickly
    try:
        expected_reject, expected, _, _ = multipletests(np.array(p), alpha=alpha, method="holm")
    finally:
        gc.unfreeze()
    assert reject.tolist() == expected_reject.tolist()
    np.testing.assert_allclose(adjusted, expected, rtol=1e-12, atol=0)


def test_identical_methods_are_not_significant():
    v = np.linspace(0, 1, 10)
    tests = pairwise_tests({"a": v, "b": v.copy()}, correction="hommel")
    assert tests.loc[0, "p"] == 1.0 and not tests.loc[0, "significant"]
    assert significance_marks(["a", "b"], tests) == {"a": "-", "b": "-"}


def test_block_ranks_best_gets_m():
    means = pd.DataFrame({"plain": [0.1, 0.5], "rctx": [0.2, 0.5], "octx": [0.3, 0.4]})
    ranks = block_ranks(means)
    assert ranks.loc[0].tolist() == [1.0, 2.0, 3.0]
    assert ranks.loc[1].tolist() == [2.5, 2.5, 1.0]
