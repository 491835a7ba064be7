"""Saving and loading a fitted controller.

A controller folder holds

- ``controller.json``: format name and version, the ctxnet version, the decision
  settings, the detector settings and rest calibration (thresholds), the structure (as
  :meth:`BoxStructure.to_dict`), the binding and the recognizer's class;
- ``model.joblib``: the fitted recognizer, feature extractor and rest veto (or None),
  pickled by joblib;
- ``model.onnx`` (only for a controller scoring with onnxruntime): the exported network,
  whose SHA-256 ``controller.json`` records.

:func:`load_controller` checks the format and version first, then that the recognizer in
``model.joblib`` has the structure and binding ``controller.json`` names, and that
``model.onnx`` is the file saved with them (its SHA-256) and makes the recognizer's decisions
(:class:`ctxnet.online.onnx_export.OnnxScorer` checks a probe batch), so that files of
different controllers are never mixed; every failure names the offending file.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import joblib

from ctxnet import __version__
from ctxnet.data import atomic_path, atomic_write
from ctxnet.online.detector import DetectorConfig
from ctxnet.online.envelope import RestCalibration

FORMAT = "ctxnet-controller"
VERSION = 1
JSON_FILE, MODEL_FILE, ONNX_FILE = "controller.json", "model.joblib", "model.onnx"


class ControllerFileError(ValueError):
    """A controller folder that cannot be loaded (names the file and the reason)."""


def describe(controller) -> dict:
    """The JSON document of a controller."""
    rec = controller.recognizer
    cal = controller.calibration
    return {
        "format": FORMAT, "version": VERSION, "ctxnet_version": __version__,
        "recognizer": f"{type(rec).__module__}.{type(rec).__qualname__}",
        "settings": controller.settings(),
        "detector": controller.detector_config.to_dict(),
        "calibration": None if cal is None else cal.to_dict(),
        "thresholds": None if cal is None else list(controller.thresholds),
        "structure": rec.bound_.structure.to_dict(),
        "binding": list(rec.binding_),
        "scorer": "onnx" if getattr(controller.scorer, "onnx_model", None) else "native",
        "veto": None if controller.veto is None else {"threshold": controller.veto.threshold},
    }


def save_controller(controller, path) -> Path:
    """Write ``controller`` to the folder ``path`` (created); returns the folder."""
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    doc = describe(controller)
    # Each file atomically, controller.json (which the loader reads first) last.
    with atomic_path(folder / MODEL_FILE) as tmp:
        joblib.dump({"recognizer": controller.recognizer, "features": controller.features,
                     "veto": controller.veto}, tmp)
    if doc["scorer"] == "onnx":
        doc["onnx_sha256"] = hashlib.sha256(controller.scorer.onnx_model).hexdigest()
        with atomic_path(folder / ONNX_FILE) as tmp:
            tmp.write_bytes(controller.scorer.onnx_model)
    atomic_write(folder / JSON_FILE, json.dumps(doc, indent=2, sort_keys=True))
    return folder


def _read_json(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise ControllerFileError(f"{path}: missing; is {path.parent} a saved "
                                  "controller?") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ControllerFileError(f"{path}: not a readable controller file ({exc})") from exc
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ControllerFileError(f"{path}: not a {FORMAT} file")
    if doc.get("version") != VERSION:
        raise ControllerFileError(f"{path}: format version {doc.get('version')!r}, but this "
                                  f"ctxnet reads version {VERSION}; save the controller again")
    return doc


def load_controller(path, controller_class):
    """Rebuild a controller written by :func:`save_controller` (fresh stream, initial box).

    ``controller_class`` is :class:`ctxnet.online.Controller` (or a subclass), passed in
    so that this module and the controller's do not import each other.
    """
    folder = Path(path)
    doc = _read_json(folder / JSON_FILE)
    model_path = folder / MODEL_FILE
    try:
        parts = joblib.load(model_path)
        recognizer, features, veto = parts["recognizer"], parts["features"], parts.get("veto")
    except FileNotFoundError:
        raise ControllerFileError(f"{model_path}: missing (saved together with "
                                  f"{JSON_FILE})") from None
    except Exception as exc:  # truncated or foreign pickles raise all kinds of errors
        raise ControllerFileError(f"{model_path}: unreadable or corrupt ({type(exc).__name__}: "
                                  f"{exc})") from exc
    if (list(recognizer.binding_) != doc["binding"]
            or recognizer.bound_.structure.to_dict() != doc["structure"]):
        raise ControllerFileError(f"{model_path}: its recognizer's structure or binding differs "
                                  f"from {folder / JSON_FILE}: the files belong to different "
                                  "controllers")
    if (doc.get("veto") is None) != (veto is None):
        raise ControllerFileError(f"{model_path}: {'no' if veto is None else 'a'} rest veto, but "
                                  f"{folder / JSON_FILE} says veto={doc.get('veto')}: the files "
                                  "belong to different controllers")
    scorer = None
    if doc["scorer"] == "onnx":
        from ctxnet.online.onnx_export import OnnxScorer

        onnx_path = folder / ONNX_FILE
        try:
            model = onnx_path.read_bytes()
        except OSError as exc:
            raise ControllerFileError(f"{onnx_path}: cannot be read ({exc})") from None
        stored = doc.get("onnx_sha256")  # absent in folders saved before session 29
        if stored is not None and hashlib.sha256(model).hexdigest() != stored:
            raise ControllerFileError(f"{onnx_path}: not the network saved with "
                                      f"{folder / JSON_FILE} (its SHA-256 differs): the files "
                                      "belong to different controllers")
        try:
            scorer = OnnxScorer(model, recognizer)
        except Exception as exc:
            raise ControllerFileError(f"{onnx_path}: cannot be loaded ({type(exc).__name__}: "
                                      f"{exc})") from exc
    json_path = folder / JSON_FILE
    try:  # every stored value is checked by the class it builds; name the file and key
        cal = doc["calibration"]
        return controller_class(
            recognizer, features, **doc["settings"], detector=DetectorConfig(**doc["detector"]),
            calibration=None if cal is None else RestCalibration.from_dict(cal),
            scorer=scorer, veto=veto)
    except KeyError as exc:
        raise ControllerFileError(f"{json_path}: no key {exc.args[0]!r}; save the controller "
                                  "again") from None
    except (TypeError, ValueError) as exc:
        raise ControllerFileError(f"{json_path}: {exc}") from None
