"""Users' own recordings in a plain folder layout.

``<root>/dataset.yaml``::

    name: my_study             # required
    sampling_rate: 1000        # required, Hz
    classes:                   # required: class directory -> class name (or a list of names)
      rest: No Movement
      fist: Power Grip
    channels: [ECU, FCR, ...]  # optional channel names

and ``<root>/<subject>/<class directory>/<trial>.npy`` or ``.csv`` (comma separated, no
header), rows = samples, columns = channels. Classes keep the order of ``dataset.yaml``.
"""

from __future__ import annotations

import math
import warnings
from functools import partial
from pathlib import Path

import yaml

from ctxnet.data.errors import DataError
from ctxnet.data.io import natural_key, read_csv_matrix, read_npy_matrix
from ctxnet.data.source import Entry, Source, require_root

REQUIRED = {"name": str, "sampling_rate": (int, float), "classes": (dict, list)}


def read_manifest(path: Path) -> dict:
    """Load and check ``dataset.yaml``; errors name the file and the field."""
    if not path.exists():
        raise DataError(f"{path}: missing; a folder dataset needs a dataset.yaml manifest")
    try:
        manifest = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise DataError(f"{path}: malformed YAML ({exc})") from exc
    if not isinstance(manifest, dict):
        raise DataError(f"{path}: expected a mapping of fields, got {type(manifest).__name__}")
    for field, kinds in REQUIRED.items():
        if field not in manifest:
            raise DataError(f"{path}: field {field!r} missing")
        if not isinstance(manifest[field], kinds) or isinstance(manifest[field], bool):
            raise DataError(f"{path}: field {field!r} has the wrong type ({manifest[field]!r})")
    if not math.isfinite(manifest["sampling_rate"]) or manifest["sampling_rate"] <= 0:
        raise DataError(f"{path}: field 'sampling_rate' must be a finite positive number of "
                        f"Hz, got {manifest['sampling_rate']!r}")
    classes = manifest["classes"]
    if isinstance(classes, list):
        if any(c is None or str(c).strip() == "" for c in classes):
            raise DataError(f"{path}: field 'classes' has an empty entry ({classes!r})")
        classes = {str(c): str(c) for c in classes}
    if not classes:
        raise DataError(f"{path}: field 'classes' is empty")
    empty = [k for k, v in classes.items() if v is None or str(v).strip() == ""]
    if empty:  # `rest:` with no value would name the class "None"
        raise DataError(f"{path}: field 'classes': {empty[0]!r} has no name; give one "
                        f"({empty[0]}: <name>) or list the folders as names")
    manifest["classes"] = {str(k): str(v) for k, v in classes.items()}
    channels = manifest.get("channels")
    if channels is not None and not isinstance(channels, list):
        raise DataError(f"{path}: field 'channels' must be a list of names")
    return manifest


class FolderDataset(Source):
    """Reader of the folder layout described in the module docstring."""

    name = "folder"

    def __init__(self, root=None, **selection):
        super().__init__(**selection)
        self.root = root
        self._manifest = None

    @property
    def manifest(self) -> dict:
        if self._manifest is None:
            root = require_root(
                self.root, self.name,
                "It is your own recordings: <root>/dataset.yaml and "
                "<root>/<subject>/<class>/<trial>.npy|.csv.",
            )
            self._manifest = read_manifest(root / "dataset.yaml")
            self.name = str(self._manifest["name"])
            self.channel_names = self._manifest.get("channels")
        return self._manifest

    @property
    def fs(self) -> float:
        return float(self.manifest["sampling_rate"])

    def class_catalogue(self):
        return list(self.manifest["classes"].items())

    def index(self) -> list[Entry]:
        classes = self.manifest["classes"]
        root = Path(self.root)
        entries = []
        def folders(parent: Path):  # hidden ones (.ipynb_checkpoints, .git) are not data
            return [p for p in parent.iterdir() if p.is_dir() and not p.name.startswith(".")]

        subjects = sorted(folders(root), key=lambda p: natural_key(p.name))
        for subject in subjects:
            loose = sorted(f.name for f in subject.iterdir() if f.is_file()
                           and f.suffix.lower() in (".npy", ".csv") and not f.name.startswith("."))
            if loose:  # a recording outside a class folder would be left out without a word
                raise DataError(f"{subject}: {loose[:3]} lie directly in the subject's folder; "
                                "put each recording in its class folder, "
                                "<subject>/<class>/<trial>.npy|.csv")
            for class_dir in sorted(folders(subject)):
                if class_dir.name not in classes:
                    raise DataError(
                        f"{class_dir}: class directory {class_dir.name!r} is not listed in "
                        f"{root / 'dataset.yaml'} (classes: {list(classes)})"
                    )
                found = len(entries)
                for f in sorted(class_dir.iterdir(), key=lambda p: natural_key(p.name)):
                    reader = {".npy": read_npy_matrix,
                              ".csv": read_csv_matrix}.get(f.suffix.lower())  # 3.CSV too
                    if reader is None or f.name.startswith("."):
                        continue
                    entries.append(
                        Entry(subject.name, class_dir.name, classes[class_dir.name], None,
                              f.stem, str(f), partial(reader, f))
                    )
                if len(entries) == found:
                    warnings.warn(f"{class_dir}: no .npy or .csv file; subject {subject.name} "
                                  f"has no recording of class {class_dir.name!r}", stacklevel=2)
        if not entries:
            raise DataError(
                f"dataset {self.name!r}: no files matched <subject>/<class>/<trial>.npy|.csv "
                f"under {root}"
            )
        return entries
