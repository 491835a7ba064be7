"""Optimisation problem 1 (each box on its own): families, cardinalities, solvers."""

from itertools import combinations
from math import comb
from pathlib import Path

import pytest

from ctxnet.boxes import (
    BoxStructure,
    admissible_class_sets,
    n_admissible,
    nested_admissible,
    solve_box,
    solve_boxes,
)

CONF = Path(__file__).resolve().parents[1] / "conf" / "structure"
NAMES = ["signalset1", "signalset2", "signalset3", "twelve_class"]


def load(name):
    return BoxStructure.from_yaml(CONF / f"{name}.yaml")


def score(box, classes):
    # Deterministic and box-dependent: prefers particular class combinations.
    return sum((c + 1) * (box + 2) % 7 for c in classes) + 0.01 * classes[0]


@pytest.mark.parametrize("name", NAMES)
def test_cardinalities_match_formula(name):
    s = load(name)
    C = s.n_classes
    assert admissible_class_sets(s, 0) == [tuple(range(C))]
    for box in s.boxes[1:]:
        m = len(box.interior) + 1
        j = 0 if box.order >= 2 else None
        family = admissible_class_sets(s, box.index, opening_class=j)
        assert len(family) == comb(C - 1, m - 1) == n_admissible(s, box.index)
        assert len(set(family)) == len(family)
        closing = s.class_of(box.opened_by) if box.order == 1 else 0
        assert all(closing in f and len(f) == m for f in family)
        if box.order >= 2:
            parent = s.boxes[box.parent]
            parent_set = admissible_class_sets(s, parent.index, opening_class=1)[-1]
            pairs = nested_admissible(s, box.index, parent_set, 1)
            expected = (len(parent.interior)) * comb(C - 1, m - 1)
            assert len(pairs) == expected == n_admissible(s, box.index, nested=True)
            assert {j for j, _ in pairs} == set(parent_set) - {1}


def test_structure_method_matches_function():
    s = load("signalset3")
    assert s.admissible_class_sets("mouse") == admissible_class_sets(s, "mouse")


def test_nested_box_needs_opening_class():
    s = load("signalset3")
    with pytest.raises(ValueError, match="order 2"):
        admissible_class_sets(s, "cyl_pronation")
    with pytest.raises(ValueError, match="order 2"):
        solve_box(s, "cyl_pronation", score)
    with pytest.raises(ValueError, match="nested extension"):
        n_admissible(s, "mouse", nested=True)


def test_solve_box_is_the_exhaustive_maximum():
    s = load("signalset1")
    calls = []
    best = solve_box(s, "pronation", lambda b, c: calls.append(c) or score(b, c))
    family = admissible_class_sets(s, "pronation")
    assert best.score == max(score(best.box, f) for f in family)
    assert best.closing_class == 0 and 0 in best.classes
    assert best.n_evaluations == len(calls) == len(set(calls)) == len(family)


def test_solve_boxes_chains_nested_boxes():
    s = load("signalset1")
    solutions = solve_boxes(s, score)
    assert sorted(solutions) == list(range(1, len(s.boxes)))
    nested = s.box_index("pron_mouse")
    parent = solutions[s.box_index("pronation")]
    sol = solutions[nested]
    assert sol.closing_class in set(parent.classes) - {parent.closing_class}
    pairs = nested_admissible(s, nested, parent.classes, parent.closing_class)
    assert sol.score == max(score(nested, c) for _, c in pairs)
    # Class sets repeat across opening classes but are evaluated once.
    assert sol.n_evaluations == len({c for _, c in pairs}) < len(pairs)


def test_problem1_structure_free_of_global_binding():
    s = BoxStructure.from_dict({
        "problem": 1, "classes": list("abcde"), "primary": ["p0", "p1", "p2", "p3", "p4"],
        "secondary": ["s0", "s1"],
        "boxes": {"x": {"opened_by": "p0", "interior": ["s0", "s1", "p1"]},
                  "y": {"opened_by": "s1", "parent": "x", "interior": ["s0"]}},
    })
    solutions = solve_boxes(s, score)
    x = solutions[1]
    assert x.score == max(score(1, (0, *r)) for r in combinations(range(1, 5), 3))
    # s1 takes neither x's closing class 0 nor p1's class 1: 2 openers, each with 4 sets
    assert len(nested_admissible(s, "y", x.classes, x.closing_class)) == 2 * comb(4, 1)
    with pytest.raises(ValueError, match="depends on the parent's class set"):
        n_admissible(s, "y", nested=True)


def siblings_structure():
    return BoxStructure.from_dict({
        "problem": 1, "classes": list("abcd"), "primary": ["p0", "p1", "p2", "p3"],
        "secondary": ["x", "y"],
        "boxes": {"A": {"opened_by": "p0", "interior": ["x", "y"]},
                  "B": {"opened_by": "x", "parent": "A", "interior": ["p1"]},
                  "D": {"opened_by": "y", "parent": "A", "interior": ["p2"]}},
    })


@pytest.mark.parametrize("name", [*NAMES, "siblings"])
def test_sibling_nested_boxes_take_distinct_opening_classes(name):
    s = siblings_structure() if name == "siblings" else load(name)
    solutions = solve_boxes(s, lambda box, classes: -sum(classes))  # all want the same classes
    for parent in {b.parent for b in s.boxes[1:] if b.order >= 2}:
        opening = [solutions[b.index].closing_class for b in s.boxes
                   if b.parent == parent and b.order >= 2]
        assert len(set(opening)) == len(opening)
        assert set(opening) <= set(solutions[parent].classes) - {solutions[parent].closing_class}
    if name == "siblings":  # B cannot close on 1, the class of p1 inside it: it takes 2,
        # and D the 1 left (before session 29 B took 1, a one-class box)
        assert [solutions[s.box_index(n)].closing_class for n in ("B", "D")] == [2, 1]


def test_primary_movements_inside_a_box_keep_their_classes():
    """A primary movement inside a box (beyond the paper; accepted by the validation and
    kept at its class by problem 2) has a fixed class: every admissible set of the box
    holds it, and a nested box it opens closes on it (they used to be free)."""
    from ctxnet.boxes import admissible_class_sets, n_admissible, solve_boxes

    structure = BoxStructure.from_dict({
        "name": "p1", "problem": 1, "classes": ["A", "B", "C", "D"],
        "primary": ["a", "b", "c", "d"], "secondary": ["s", "t", "u"],
        "boxes": {"bx": {"opened_by": "a", "interior": ["b", "s"]},
                  "nest": {"opened_by": "b", "parent": "bx", "interior": ["t"]}}})
    b = structure.class_of("b")
    sets = admissible_class_sets(structure, "bx")
    assert sets == [(0, 1, 2), (0, 1, 3)] and len(sets) == n_admissible(structure, "bx")
    for prefer in (1, -1):  # large classes, then small ones
        solutions = solve_boxes(structure, lambda box, classes, p=prefer: p * sum(classes))
        bx, nest = solutions[1], solutions[2]
        assert b in bx.classes and nest.closing_class == b and b in nest.classes
        assert nest.n_evaluations == n_admissible(structure, "nest")
    assert n_admissible(structure, "nest", nested=True) == n_admissible(structure, "nest")


def test_secondary_opener_never_shares_a_class_with_a_primary_movement():
    """A nested box opened by a secondary movement: its opening class is none of the
    parent's interior primary classes (one class, one movement in the parent), nor one of
    its own interior primary classes (that would shrink its set below M_l); every pair has
    M_l classes, checked against the movements directly for every parent set."""
    from ctxnet.boxes import admissible_class_sets, n_admissible, nested_admissible, solve_box

    structure = BoxStructure.from_dict({
        "name": "mixed", "problem": 1, "classes": ["c0", "c1", "c2", "c3", "c4"],
        "primary": ["p0", "p1", "p2", "p3", "p4"], "secondary": ["s0", "s1", "s2"],
        "boxes": {"A": {"opened_by": "p0", "interior": ["p1", "s0"]},
                  "B": {"opened_by": "s0", "parent": "A", "interior": ["p2", "s1"]}}})
    nest = structure.box("B")
    p1, p2 = structure.class_of("p1"), structure.class_of("p2")
    n_pairs = 0
    for parent_set in admissible_class_sets(structure, "A"):
        for j, classes in nested_admissible(structure, "B", parent_set, 0):
            n_pairs += 1
            assert j in parent_set and j not in (0, p1, p2)
            assert len(classes) == nest.n_movements and {j, p2} <= set(classes)
    # A's sets (0,1,x), x in 2..4: s0 takes x, except x = 2 (p2's class): 2 sets x 3 others
    assert n_pairs == 2 * 3
    with pytest.raises(ValueError, match="'B'.*depends on the parent's class set"):
        n_admissible(structure, "B", nested=True)
    with pytest.raises(ValueError, match="closing class 2 is the class of a primary"):
        solve_box(structure, "B", lambda box, classes: 0.0, opening_class=p2)
