"""The application layer: what the entry points run, from a composed Hydra config.

- :mod:`~ctxnet.jobs.factory`: the recognizer of a protocol cell from its names
  (:class:`RecognizerFactory`, passed to :mod:`ctxnet.protocol`), CtxNet parameters from
  the config groups;
- :mod:`~ctxnet.jobs.evaluate`: ``evaluate.py``'s comparison;
- :mod:`~ctxnet.jobs.pretraining`: LOSO pretraining (``pretrain=loso``) for both jobs;
- :mod:`~ctxnet.jobs.train`: ``train.py``'s per-subject split, pretraining, fit, scoring
  and persistence;
- :mod:`~ctxnet.jobs.replay`: ``python -m ctxnet.jobs.replay`` (online replay);
- :mod:`~ctxnet.jobs.summary`: ``python -m ctxnet.jobs.summary`` (data + feature summary);
- :mod:`~ctxnet.jobs.schemas`: the structured configs (registered on import);
- :mod:`~ctxnet.jobs.errors`: one clear line, exit status 2, for a user's mistake.
"""

from ctxnet.jobs import schemas
from ctxnet.jobs.factory import (
    RecognizerFactory,
    ctxnet_recognizer,
    network_params,
    protocol_config,
    sklearn_recognizer,
)

__all__ = [
    "RecognizerFactory",
    "ctxnet_recognizer",
    "network_params",
    "protocol_config",
    "schemas",
    "sklearn_recognizer",
]
