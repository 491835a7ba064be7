"""Feature extractors as plain data (for checkpoints read with ``weights_only``) and back."""

from __future__ import annotations

import importlib

from sklearn.pipeline import FeatureUnion

# Only classes from these modules are rebuilt from a file: a spec names code to run.
_TRUSTED = ("ctxnet.features", "sklearn.pipeline")


def features_to_spec(extractor) -> dict | None:
    """``{"class": "module.Name", "params": {...}}`` of an extractor (``None`` for ``None``).

    A :class:`sklearn.pipeline.FeatureUnion` keeps its parts as ``[name, spec]`` pairs.

    Examples
    --------
    >>> from ctxnet.features import DWTFeatures
    >>> features_to_spec(DWTFeatures(level=2))["params"]["level"]
    2
    """
    if extractor is None:
        return None
    cls = type(extractor)
    params = extractor.get_params(deep=False)
    if isinstance(extractor, FeatureUnion):
        params["transformer_list"] = [[name, features_to_spec(part)]
                                      for name, part in extractor.transformer_list]
    return {"class": f"{cls.__module__}.{cls.__qualname__}", "params": params}


def features_from_spec(spec: dict | None):
    """The (unfitted) extractor of :func:`features_to_spec`; only project and sklearn classes.

    Examples
    --------
    >>> from ctxnet.features import DWTFeatures, TimeDomainFeatures
    >>> union = FeatureUnion([("dwt", DWTFeatures()), ("td", TimeDomainFeatures())])
    >>> type(features_from_spec(features_to_spec(union)).transformer_list[1][1]).__name__
    'TimeDomainFeatures'
    """
    if spec is None:
        return None
    module, _, name = str(spec["class"]).rpartition(".")
    if not module.startswith(_TRUSTED):
        raise ValueError(f"feature extractor {spec['class']!r} is not a class of "
                         f"{' or '.join(_TRUSTED)}: refusing to build it from a file")
    params = dict(spec["params"])
    if "transformer_list" in params:
        params["transformer_list"] = [(part_name, features_from_spec(part))
                                      for part_name, part in params["transformer_list"]]
    return getattr(importlib.import_module(module), name)(**params)
