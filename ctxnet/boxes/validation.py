"""Parsing and validation of box-structure declarations (YAML files or plain mappings).

Every check raises :class:`~ctxnet.boxes.errors.StructureError` with a message that names
the offending field, box or movement.  The output is a :class:`StructureSpec` whose boxes
are already in their final index order (initial box first, then pre-order).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ctxnet.checks import is_integer

from .errors import StructureError

INITIAL = "initial"
TOP_FIELDS = ("name", "description", "problem", "classes", "primary", "secondary", "boxes")
BOX_FIELDS = ("opened_by", "parent", "interior")


@dataclass(frozen=True)
class BoxSpec:
    """A validated box: its parent is given as an index into the final box list."""

    name: str
    parent: int | None
    opened_by: str | None
    interior: tuple[str, ...]
    order: int


@dataclass(frozen=True)
class StructureSpec:
    """A validated structure declaration; ``boxes[0]`` is the implicit initial box."""

    name: str
    description: str
    problem: int
    class_names: tuple[str, ...]
    primary: tuple[str, ...]
    secondary: tuple[str, ...]
    boxes: tuple[BoxSpec, ...]


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate mapping keys (PyYAML silently keeps the last one)."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            line = key_node.start_mark.line + 1
            raise StructureError(f"key {key!r} declared twice in the same mapping (line {line})")
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file, refusing duplicate keys (e.g. a box declared twice)."""
    with open(path, encoding="utf-8") as handle:
        return yaml.load(handle, Loader=_UniqueKeyLoader)  # noqa: S506 - SafeLoader subclass


def _type_name(value: Any) -> str:
    return type(value).__name__


def _check_str(value: Any, field: str, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise StructureError(
            f"{where}: field {field!r} must be a non-empty string, got {_type_name(value)} "
            f"{value!r}"
        )
    return value


def _check_str_list(value: Any, field: str, where: str) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise StructureError(
            f"{where}: field {field!r} must be a list of strings, got {_type_name(value)} "
            f"{value!r}"
        )
    return tuple(_check_str(item, f"{field}[{i}]", where) for i, item in enumerate(value))


def _check_unique(names: Sequence[str], what: str, where: str) -> None:
    seen: set[str] = set()
    for item in names:
        if item in seen:
            raise StructureError(f"{where}: {what} {item!r} declared twice")
        seen.add(item)


def _check_fields(data: Any, allowed: Sequence[str], where: str) -> Mapping:
    if not isinstance(data, Mapping):
        raise StructureError(f"{where} must be a mapping, got {_type_name(data)} {data!r}")
    for key in data:
        if key not in allowed:
            raise StructureError(
                f"{where}: unknown field {key!r} (expected one of {', '.join(allowed)})"
            )
    return data


def to_plain(data: Any) -> Any:
    """Turn an OmegaConf ``DictConfig`` (e.g. a Hydra ``cfg.structure``) into plain containers."""
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf
    except ImportError:  # pragma: no cover - omegaconf ships with hydra-core
        return data
    if isinstance(data, (DictConfig, ListConfig)):
        return OmegaConf.to_container(data, resolve=True)
    return data


def parse_structure(data: Any, default_name: str = "structure") -> StructureSpec:
    """Validate a structure declaration and return it with boxes in index order.

    Parameters
    ----------
    data : mapping
        The declaration (see ``conf/structure/*.yaml`` for the layout).
    default_name : str
        Name used when the declaration has no ``name`` field.

    Returns
    -------
    StructureSpec

    Raises
    ------
    StructureError
        On any malformed field, unknown or duplicated movement, bad box tree or size.
    """
    data = _check_fields(to_plain(data), TOP_FIELDS, "structure")
    where = "structure"
    for required in ("classes", "primary"):
        if required not in data:
            raise StructureError(f"{where}: missing required field {required!r}")
    name = _check_str(data.get("name", default_name), "name", where)
    where = f"structure {name!r}"
    description = data.get("description", "")
    if not isinstance(description, str):
        raise StructureError(f"{where}: field 'description' must be a string")
    problem = data.get("problem", 2)
    if not is_integer(problem) or problem not in (1, 2):
        raise StructureError(
            f"{where}: field 'problem' must be the integer 1 or 2, got {problem!r}"
        )
    classes = _check_str_list(data["classes"], "classes", where)
    primary = _check_str_list(data["primary"], "primary", where)
    secondary = _check_str_list(data.get("secondary", []), "secondary", where)
    if not classes:
        raise StructureError(f"{where}: field 'classes' must list at least one class")
    _check_unique(classes, "class", where)
    if len(primary) != len(classes):
        raise StructureError(
            f"{where}: 'primary' must give one movement per class "
            f"({len(classes)} classes, {len(primary)} primary movements)"
        )
    _check_unique(primary + secondary, "movement", where)
    if problem == 2 and len(secondary) != len(classes):
        raise StructureError(
            f"{where}: problem 2 needs exactly one secondary movement per class "
            f"({len(classes)} classes, {len(secondary)} secondary movements)"
        )
    boxes = data.get("boxes", {})
    if not isinstance(boxes, Mapping):
        raise StructureError(f"{where}: field 'boxes' must be a mapping of box name to box")
    raw = {box: _parse_box(box, spec, set(primary + secondary), len(classes))
           for box, spec in boxes.items()}
    return StructureSpec(name, description, problem, classes, primary, secondary,
                         _order_boxes(raw, primary))


def _parse_box(box: Any, spec: Any, movements: set[str], n_classes: int) -> tuple:
    """Check one box's own fields; returns ``(parent name, opened_by, interior)``."""
    if not isinstance(box, str) or not box.strip():
        raise StructureError(f"box names must be non-empty strings, got {box!r}")
    where = f"box {box!r}"
    if box == INITIAL:
        raise StructureError(f"{where}: the name {INITIAL!r} is reserved for the initial box")
    spec = _check_fields(spec, BOX_FIELDS, where)
    for required in ("opened_by", "interior"):
        if required not in spec:
            raise StructureError(f"{where}: missing required field {required!r}")
    opened_by = _check_str(spec["opened_by"], "opened_by", where)
    parent = _check_str(spec.get("parent", INITIAL), "parent", where)
    interior = _check_str_list(spec["interior"], "interior", where)
    for movement in (opened_by, *interior):
        if movement not in movements:
            raise StructureError(f"{where}: unknown movement {movement!r}")
    if not interior:
        raise StructureError(f"{where} is empty: its interior must list at least one movement")
    _check_unique(interior, "interior movement", where)
    if opened_by in interior:
        # Opening and closing share one class, so the box would need that class twice.
        raise StructureError(
            f"{where}: its opening movement {opened_by!r} also appears in its interior"
        )
    if len(interior) + 1 > n_classes:
        raise StructureError(
            f"{where} has {len(interior) + 1} movements (closing + {len(interior)} interior) "
            f"but the structure has only {n_classes} classes"
        )
    return parent, opened_by, interior


def _order_boxes(raw: dict[str, tuple], primary: tuple[str, ...]) -> tuple[BoxSpec, ...]:
    """Resolve parents, reject cycles and double openings, and order boxes in pre-order."""
    children: dict[str, list[str]] = {INITIAL: []}
    for box, (parent, _, _) in raw.items():
        if parent != INITIAL and parent not in raw:
            raise StructureError(f"box {box!r}: parent {parent!r} is not a declared box")
        children.setdefault(parent, []).append(box)
    for box in raw:
        chain = [box]
        while chain[-1] != INITIAL:
            chain.append(raw[chain[-1]][0])
            if chain[-1] in chain[:-1]:
                loop = " -> ".join(chain[chain.index(chain[-1]):])
                raise StructureError(f"box {box!r}: cycle in box parents ({loop})")
    interiors = {INITIAL: primary, **{box: spec[2] for box, spec in raw.items()}}
    openings: dict[tuple[str, str], str] = {}
    for box, (parent, opened_by, _) in raw.items():
        if opened_by not in interiors[parent]:
            raise StructureError(
                f"box {box!r} is opened by {opened_by!r}, which its parent box {parent!r} "
                f"does not contain"
            )
        if (parent, opened_by) in openings:
            raise StructureError(
                f"box {box!r} is reachable twice: movement {opened_by!r} in box {parent!r} "
                f"already opens box {openings[parent, opened_by]!r}"
            )
        openings[parent, opened_by] = box
    ordered = [BoxSpec(INITIAL, None, None, primary, 0)]
    index = {INITIAL: 0}

    def visit(parent: str) -> None:
        for box in children.get(parent, ()):
            _, opened_by, interior = raw[box]
            parent_spec = ordered[index[parent]]
            index[box] = len(ordered)
            ordered.append(BoxSpec(box, index[parent], opened_by, interior, parent_spec.order + 1))
            visit(box)

    visit(INITIAL)
    return tuple(ordered)
