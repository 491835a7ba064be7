"""Sequence generation on the three shipped structures."""

from __future__ import annotations

import pytest

from ctxnet.boxes import BoxStructure
from ctxnet.criteria.sequences import CLOSE, OPEN, format_sequence, movement_sequences, step_classes
from tests.conftest import CONF


def load(name):
    return BoxStructure.from_yaml(CONF / "structure" / f"{name}.yaml")


@pytest.mark.parametrize("name, n_paths", [("signalset1", 4), ("signalset2", 2), ("signalset3", 4)])
def test_one_sequence_per_path_and_every_box_activated(name, n_paths):
    structure = load(name)
    sequences = movement_sequences(structure)
    assert len(sequences) == len(structure.paths()) == n_paths
    activated = {step.box for seq in sequences for step in seq}
    assert activated == set(range(len(structure.boxes)))
    for seq in sequences:
        # Boxes open and close like brackets, and every step is decided in the open box.
        stack = [0]
        for step in seq:
            assert step.box == stack[-1]
            if step.action == OPEN:
                stack.append(step.target)
            elif step.action == CLOSE:
                assert stack.pop() == step.target
        assert stack == [0]


def test_signalset3_nested_path_follows_the_rule():
    structure = load("signalset3")
    nested = [s for s in movement_sequences(structure) if len(s) == 7][0]
    assert format_sequence(nested) == (
        "cylindrical grip (+)  supination  pronation (+)  wrist flexion  wrist extension  "
        "pronation (-)  cylindrical grip (-)"
    )
    binding = structure.feasible_bindings()[0]
    classes = step_classes(structure, nested, binding)
    sup, pron, wf, we = (binding[structure.secondary.index(m)] for m in
                         ("supination", "pronation", "wrist flexion", "wrist extension"))
    assert classes.tolist() == [5, sup, pron, wf, we, pron, 5]


def test_structure_without_boxes_performs_every_primary_movement():
    structure = BoxStructure.from_dict({
        "name": "flat", "problem": 2, "classes": ["a", "b"], "primary": ["ma", "mb"],
        "secondary": ["sa", "sb"], "boxes": {},
    })
    (only,) = movement_sequences(structure)
    assert [s.movement for s in only] == ["ma", "mb"] and {s.box for s in only} == {0}
