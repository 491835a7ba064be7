"""Structured configs (Hydra ConfigStore): typed schemas under the YAML groups.

``conf/protocol/default.yaml`` and ``conf/online/default.yaml`` start from these schemas
(``defaults: [schema, _self_]``), so a value of the wrong type (``protocol.n_folds=ten``)
or an unknown key fails when the config is composed, naming the key. The schemas are the
settings' own dataclasses (:class:`ctxnet.protocol.ProtocolConfig`,
:class:`ctxnet.online.DetectorConfig`); the controller's keys are typed here. Importing
:mod:`ctxnet.jobs` registers them.
"""

from __future__ import annotations

import typing
from dataclasses import MISSING as NO_DEFAULT
from dataclasses import dataclass, field, fields, make_dataclass

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from ctxnet.online import DetectorConfig
from ctxnet.protocol import ProtocolConfig


@dataclass
class ProtocolSchema(ProtocolConfig):
    """:class:`ctxnet.protocol.ProtocolConfig` as a Hydra node (instantiable)."""

    _target_: str = "ctxnet.protocol.ProtocolConfig"


@dataclass
class ControllerSchema:
    """Types of the keyword arguments of :class:`ctxnet.online.Controller` in the config."""

    window_ms: float | None = MISSING
    step_ms: float | None = None
    combine: str = MISSING
    score: str = MISSING
    temperature: float = MISSING
    reject_below: float = MISSING
    fold_linear: bool = MISSING
    threads: int | None = MISSING


def _unfrozen(cls: type, name: str) -> type:
    """A mutable dataclass with the fields, types and defaults of a frozen one.

    Hydra merges the YAML into the schema node, which a frozen dataclass makes read-only.
    """
    hints = typing.get_type_hints(cls)
    return make_dataclass(name, [(f.name, hints[f.name], field(default=f.default))
                                 for f in fields(cls) if f.default is not NO_DEFAULT])


DetectorSchema = _unfrozen(DetectorConfig, "DetectorSchema")


@dataclass
class OnlineSchema:
    """The ``online`` group: controller settings and the detector's."""

    controller: ControllerSchema = field(default_factory=ControllerSchema)
    detector: DetectorSchema = field(default_factory=DetectorSchema)


def register_configs() -> None:
    """Store the schemas as ``protocol/schema`` and ``online/schema``."""
    store = ConfigStore.instance()
    store.store(group="protocol", name="schema", node=ProtocolSchema)
    store.store(group="online", name="schema", node=OnlineSchema)


register_configs()
