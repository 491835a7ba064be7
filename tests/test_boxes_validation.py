"""Every validation error of a box-structure declaration, and its message."""

import copy
import re
from pathlib import Path

import pytest

from ctxnet.boxes import BoxStructure, InfeasibleStructureError, StructureError

ROOT = Path(__file__).resolve().parents[1]

BASE = {
    "name": "toy",
    "classes": ["a", "b", "c", "d"],
    "primary": ["p0", "p1", "p2", "p3"],
    "secondary": ["s0", "s1", "s2", "s3"],
    "boxes": {
        "one": {"opened_by": "p0", "interior": ["s0", "s1"]},
        "nested": {"opened_by": "s1", "parent": "one", "interior": ["s2"]},
        "two": {"opened_by": "p1", "interior": ["s2", "s3"]},
    },
}


def variant(**changes):
    """BASE with top-level fields replaced; ``box__<name>`` replaces a whole box."""
    data = copy.deepcopy(BASE)
    for key, value in changes.items():
        if key.startswith("box__"):
            data["boxes"][key[5:]] = value
        else:
            data[key] = value
    return data


def raises(data, *fragments, error=StructureError):
    with pytest.raises(error) as info:
        BoxStructure.from_dict(data)
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)
    return info.value


def test_base_is_valid():
    s = BoxStructure.from_dict(BASE)
    assert [b.name for b in s.boxes] == ["initial", "one", "nested", "two"]


def test_structure_error_is_value_error():
    assert issubclass(StructureError, ValueError)
    assert issubclass(InfeasibleStructureError, StructureError)


def test_unknown_movement_in_interior():
    raises(variant(box__one={"opened_by": "p0", "interior": ["s0", "nope"]}),
           "box 'one'", "unknown movement 'nope'")


def test_unknown_movement_opening():
    raises(variant(box__two={"opened_by": "ghost", "interior": ["s3"]}),
           "box 'two'", "unknown movement 'ghost'")


def test_movement_declared_twice_across_lists():
    raises(variant(secondary=["s0", "s1", "p2", "s3"]), "movement 'p2' declared twice")


def test_movement_declared_twice_in_interior():
    raises(variant(box__two={"opened_by": "p1", "interior": ["s2", "s2"]}),
           "box 'two'", "'s2' declared twice")


def test_class_declared_twice():
    raises(variant(classes=["a", "b", "a", "d"]), "class 'a' declared twice")


def test_box_declared_twice_in_yaml(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text(
        "classes: [a, b]\nprimary: [p0, p1]\nsecondary: [s0, s1]\nboxes:\n"
        "  one: {opened_by: p0, interior: [s0]}\n  one: {opened_by: p1, interior: [s1]}\n"
    )
    with pytest.raises(StructureError, match="key 'one' declared twice"):
        BoxStructure.from_yaml(path)


def test_opened_by_movement_not_in_parent():
    raises(variant(box__nested={"opened_by": "s3", "parent": "one", "interior": ["s2"]}),
           "box 'nested'", "'s3'", "parent box 'one' does not contain")


def test_opened_by_secondary_at_top_level():
    raises(variant(box__two={"opened_by": "s3", "interior": ["s2"]}),
           "box 'two'", "parent box 'initial' does not contain")


def test_unknown_parent():
    raises(variant(box__nested={"opened_by": "s1", "parent": "nowhere", "interior": ["s2"]}),
           "box 'nested'", "parent 'nowhere' is not a declared box")


def test_empty_box():
    raises(variant(box__two={"opened_by": "p1", "interior": []}), "box 'two' is empty")


def test_box_reachable_twice():
    raises(variant(box__three={"opened_by": "p1", "interior": ["s0"]}),
           "box 'three' is reachable twice", "already opens box 'two'")


def test_cycle():
    data = variant(
        box__x={"opened_by": "s0", "parent": "y", "interior": ["s1"]},
        box__y={"opened_by": "s1", "parent": "x", "interior": ["s0"]},
    )
    error = raises(data, "cycle in box parents")
    assert re.search(r"x -> y -> x|y -> x -> y", str(error))


def test_self_parent_is_a_cycle():
    raises(variant(box__z={"opened_by": "s0", "parent": "z", "interior": ["s1"]}),
           "box 'z'", "cycle in box parents (z -> z)")


def test_opening_movement_inside_own_box():
    raises(variant(box__two={"opened_by": "p1", "interior": ["p1", "s2"]}),
           "box 'two'", "opening movement 'p1' also appears in its interior")


def test_more_movements_than_classes():
    raises(variant(box__two={"opened_by": "p1", "interior": ["s0", "s1", "s2", "s3"]}),
           "box 'two' has 5 movements", "only 4 classes")


def test_problem2_needs_c_secondary_movements():
    raises(variant(secondary=["s0", "s1", "s2"], boxes={}),
           "problem 2 needs exactly one secondary movement per class", "3 secondary")


def test_problem1_accepts_other_secondary_counts():
    s = BoxStructure.from_dict(variant(problem=1, secondary=["s0", "s1", "s2"],
                                       box__two={"opened_by": "p1", "interior": ["s2"]}))
    assert s.problem == 1
    with pytest.raises(StructureError, match="problem 1"):
        s.n_feasible()


def test_primary_count_must_match_classes():
    raises(variant(primary=["p0", "p1", "p2"]), "one movement per class")


def test_reserved_initial_name():
    raises(variant(box__initial={"opened_by": "p2", "interior": ["s0"]}), "reserved")


@pytest.mark.parametrize(
    ("changes", "fragments"),
    [
        ({"classes": "a b c d"}, ["field 'classes' must be a list of strings"]),
        ({"primary": ["p0", 1, "p2", "p3"]}, ["field 'primary[1]' must be a non-empty string"]),
        ({"name": 3}, ["field 'name' must be a non-empty string"]),
        ({"problem": "2"}, ["field 'problem' must be the integer 1 or 2"]),
        ({"problem": True}, ["field 'problem' must be the integer 1 or 2"]),
        ({"boxes": ["one"]}, ["field 'boxes' must be a mapping"]),
        ({"colour": "red"}, ["unknown field 'colour'"]),
        ({"box__two": ["p1", "s2"]}, ["box 'two' must be a mapping"]),
        ({"box__two": {"opened_by": ["p1"], "interior": ["s2"]}},
         ["box 'two'", "field 'opened_by' must be a non-empty string"]),
        ({"box__two": {"opened_by": "p1", "interior": "s2"}},
         ["box 'two'", "field 'interior' must be a list of strings"]),
        ({"box__two": {"opened_by": "p1", "interior": None}},
         ["box 'two'", "field 'interior' must be a list of strings"]),
        ({"box__two": {"opened_by": "p1", "parent": 0, "interior": ["s2"]}},
         ["box 'two'", "field 'parent' must be a non-empty string"]),
        ({"box__two": {"opened_by": "p1", "interior": ["s2"], "colour": 1}},
         ["box 'two'", "unknown field 'colour'"]),
        ({"box__two": {"interior": ["s2"]}}, ["box 'two'", "missing required field 'opened_by'"]),
    ],
)
def test_wrong_field_types(changes, fragments):
    raises(variant(**changes), *fragments)


def test_missing_required_top_field():
    data = variant()
    del data["primary"]
    raises(data, "missing required field 'primary'")


def test_not_a_mapping():
    raises(["classes"], "structure must be a mapping")


def test_empty_feasible_set_names_conflicting_boxes():
    # Three secondary movements share boxes with the primaries of classes 0 and 1 so that
    # only classes {2, 3} remain for them: Hall's condition fails.
    data = {
        "name": "clash",
        "classes": ["a", "b", "c", "d"],
        "primary": ["p0", "p1", "p2", "p3"],
        "secondary": ["s0", "s1", "s2", "s3"],
        "boxes": {
            "zero": {"opened_by": "p0", "interior": ["s0", "s1", "s2"]},
            "one": {"opened_by": "p1", "interior": ["s0", "s1", "s2"]},
            "free": {"opened_by": "p3", "interior": ["s3"]},
        },
    }
    error = raises(data, "no feasible binding", "rearrange the structure of boxes",
                   error=InfeasibleStructureError)
    assert error.boxes == ("zero", "one")
    assert set(error.movements) == {"s0", "s1", "s2"}
    # The same declaration can still be inspected when the check is skipped.
    s = BoxStructure.from_dict(data, check_feasible=False)
    assert s.n_feasible() == 0 and s.feasible_bindings() == []


def test_shipped_configs_say_they_are_reconstructions():
    for name in ("signalset1", "signalset2", "signalset3"):
        text = (ROOT / "conf" / "structure" / f"{name}.yaml").read_text()
        assert "RECONSTRUCTION" in text and "figure" in text
    assert "SYNTHETIC" in (ROOT / "conf" / "structure" / "twelve_class.yaml").read_text()


def test_an_infeasible_or_misfit_binding_is_refused_where_class_sets_are_read():
    from itertools import permutations

    from ctxnet.boxes import BindingError
    from ctxnet.boxes.render import describe

    s = BoxStructure.from_yaml(Path(__file__).resolve().parents[1] / "conf" / "structure"
                               / "signalset3.yaml")
    feasible_set = set(s.feasible_bindings())
    infeasible = next(b for b in permutations(range(6)) if b not in feasible_set)
    with pytest.raises(BindingError, match="infeasible"):
        s.class_sets(infeasible)
    with pytest.raises(BindingError, match="infeasible"):
        describe(s, infeasible)
    with pytest.raises(BindingError, match="has 7 entries; structure 'signalset3' has 6"):
        s.box_classes((0, 1, 2, 3, 4, 5, 0))
    feasible = s.feasible_bindings()[0]
    assert s.class_sets(feasible) == set(s.box_classes(feasible))
