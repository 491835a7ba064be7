"""BoxStructure API on the shipped structures: boxes, bindings, tables, paths, rendering."""

from math import factorial
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from ctxnet.boxes import BindingError, Box, BoxStructure, StructureError, Transition

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf" / "structure"
SHIPPED = {"signalset1": 13152, "signalset2": 48, "signalset3": 160}


def load(name):
    return BoxStructure.from_yaml(CONF / f"{name}.yaml")


@pytest.fixture(scope="module")
def s3():
    return load("signalset3")


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_counts(name):
    s = load(name)
    assert s.name == name
    assert len(s.secondary) == s.n_classes
    assert s.n_feasible() == SHIPPED[name] == len(s.feasible_bindings())


def test_twelve_class_is_large():
    s = load("twelve_class")
    assert s.n_classes == 12
    assert 10**6 < s.n_feasible() < factorial(12)


def test_boxes_of_signalset3(s3):
    names = [b.name for b in s3.boxes]
    assert names == ["initial", "mouse", "hook", "key", "cylindrical", "cyl_pronation"]
    initial, cyl, nested = s3.boxes[0], s3.box("cylindrical"), s3.box("cyl_pronation")
    assert isinstance(initial, Box)
    assert initial.interior == s3.primary and initial.parent is None
    assert initial.opened_by is None and initial.order == 0
    assert initial.children == {"mouse grip": 1, "hook grip": 2, "key grip": 3,
                                "cylindrical grip": 4}
    assert cyl.children == {"pronation": nested.index}
    assert nested.parent == cyl.index and nested.opened_by == "pronation"
    assert [s3.order(b.name) for b in s3.boxes] == [0, 1, 1, 1, 1, 2]
    assert s3.box_index("cyl_pronation") == 5
    with pytest.raises(KeyError):
        s3.box_index("nope")
    assert hash(nested) == hash(s3.box(5))


def test_class_of(s3):
    binding = s3.feasible_bindings()[0]
    assert s3.class_of("platform grip") == 2
    assert s3.class_of("pronation", binding) == binding[1]
    with pytest.raises(ValueError, match="needs a binding"):
        s3.class_of("pronation")
    with pytest.raises(KeyError):
        s3.class_of("moonwalk", binding)


def test_bind_tables(s3):
    binding = (0, 1, 2, 3, 4, 5)
    bound = s3.bind(binding)
    assert bound.binding == binding
    assert bound.closing_class == (None, 0, 1, 3, 5, 1)
    assert bound.box_classes[s3.box_index("mouse")] == (0, 4, 5)
    assert bound.box_classes[s3.box_index("cyl_pronation")] == (1, 2, 3)
    cyl = s3.box_index("cylindrical")
    assert bound.transitions[cyl] == {
        0: Transition("supination", None, False),
        1: Transition("pronation", s3.box_index("cyl_pronation"), False),
        5: Transition("cylindrical grip", None, True),
    }
    movement, child, is_close = bound.transitions[0][5]
    assert (movement, child, is_close) == ("cylindrical grip", cyl, False)
    for b, table in enumerate(bound.transitions):
        assert tuple(sorted(table)) == bound.box_classes[b]


def test_bind_rejects_infeasible(s3):
    with pytest.raises(BindingError, match="box 'key'"):
        s3.bind((3, 1, 2, 0, 4, 5))  # supination would take key grip's class
    with pytest.raises(BindingError, match="not a permutation"):
        s3.bind((0, 0, 2, 3, 4, 5))
    assert not s3.is_feasible((0, 1, 2))


def test_paths():
    assert load("signalset3").paths() == [[0, 1], [0, 2], [0, 3], [0, 4, 5]]
    assert load("signalset1").paths() == [[0, 1, 2], [0, 3], [0, 4], [0, 5]]
    bare = BoxStructure.from_dict({"classes": ["a"], "primary": ["p"], "secondary": ["s"],
                                   "boxes": {}})
    assert bare.paths() == [[0]]


def test_class_sets(s3):
    assert len(s3.class_sets()) == 21
    one = s3.class_sets((0, 1, 2, 3, 4, 5))
    assert one == {(0, 1, 2, 3, 4, 5), (0, 4, 5), (1, 2, 3), (0, 1, 3), (0, 1, 5)}


def test_permitted_classes(s3):
    assert s3.permitted_classes() == ((0, 1, 2, 4), (0, 1, 2, 4), (0, 2, 3, 4, 5),
                                      (0, 2, 3, 4, 5), (1, 2, 3, 4, 5), (1, 2, 3, 4, 5))


def test_from_dict_accepts_dictconfig_and_round_trips(s3):
    cfg = OmegaConf.create(s3.to_dict())
    again = BoxStructure.from_dict(cfg)
    assert again.to_dict() == s3.to_dict()
    assert again.feasible_bindings() == s3.feasible_bindings()
    hydra_like = OmegaConf.load(CONF / "signalset3.yaml")
    assert BoxStructure.from_dict(hydra_like).n_feasible() == 160


def test_sample_bindings_are_feasible_and_reproducible(s3):
    draws = s3.sample_bindings(200, seed=1)
    assert draws == s3.sample_bindings(200, seed=1)
    assert all(s3.is_feasible(b) for b in draws)
    assert len(set(draws)) > 100  # 160 equally likely bindings


def test_sample_bindings_are_uniform():
    from scipy.stats import chisquare

    s = load("signalset2")
    index = {b: i for i, b in enumerate(s.feasible_bindings())}
    counts = np.bincount([index[b] for b in s.sample_bindings(4800, seed=3)], minlength=48)
    assert chisquare(counts).pvalue > 1e-3


def test_describe(s3):
    text = s3.describe()
    assert "signalset3: 6 classes, 12 movements, 5 boxes (max order 2)" in text
    assert "feasible bindings: 160 of 720" in text
    assert "[cyl_pronation] order 2, opened/closed by pronation (m8)" in text
    bound = s3.describe((0, 1, 2, 3, 4, 5))
    assert "classes [2, 3, 4]" in bound  # 1-based rendering of (1, 2, 3)


def test_plot_writes_png(s3, tmp_path):
    path = s3.plot(tmp_path / "tree.png", binding=(0, 1, 2, 3, 4, 5))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_problem1_structure_has_no_binding():
    s = BoxStructure.from_dict({"problem": 1, "classes": ["a", "b"], "primary": ["p", "q"],
                                "boxes": {"x": {"opened_by": "p", "interior": ["q"]}}})
    with pytest.raises(StructureError, match="problem 1"):
        s.bind((0, 1))
    assert "problem 1" in s.describe()
