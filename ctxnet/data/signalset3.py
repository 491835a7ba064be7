"""Signalset 3 of the paper (Al-Timemy, Khushaba et al. 2016), in its original ``.mat`` layout.

``<root>/<ID>_Force Exp/<Class>_<force>/<ID>_<Class>_<force>_t<k>.mat`` with ``<ID>`` in
``A1..A9``, ``<force>`` in ``low``, ``med``, ``high``; each file holds one variable ``t<k>``
(rows = samples, 8 to 12 channels, 2000 Hz). Trials are discovered, never assumed (some
subjects have only 3). The paper keeps the low force level and the first 8 channels, which
are this source's defaults.
"""

from __future__ import annotations

import re
import warnings
from functools import partial
from pathlib import Path

import numpy as np
import scipy.io

from ctxnet.data.errors import DataError
from ctxnet.data.io import natural_key
from ctxnet.data.source import Entry, PublishedSource, require_root

CLASSES = [
    ("Th", "thumb flexion"),
    ("Ind", "index flexion"),
    ("ThInd", "fine pinch"),
    ("ThIndMid", "tripod grip"),
    ("LRMI", "hook grip"),
    ("Ball", "spherical grip"),
]
FORCES = ("low", "med", "high")
FS = 2000.0
_FILE = re.compile(r"^(A\d+)_([A-Za-z]+)_(low|med|high)_t(\d+)\.mat$")


def read_trial_mat(path: Path, variable: str) -> np.ndarray:
    """Read the single variable ``t<k>`` of one signalset-3 trial file."""
    try:
        content = scipy.io.loadmat(path)
    except Exception as exc:  # scipy raises several unrelated types for broken files
        raise DataError(f"{path}: malformed or unreadable .mat file ({exc})") from exc
    if variable not in content:
        found = [k for k in content if not k.startswith("__")]
        raise DataError(f"{path}: variable {variable!r} missing (found {found})")
    return np.asarray(content[variable], dtype=np.float64)


class Signalset3(PublishedSource):
    """Reader of the original signalset-3 ``.mat`` files; layout in the module docstring."""

    name = "signalset3"
    default_forces = ("low",)
    sampling_rate = FS
    catalogue = CLASSES

    def index(self) -> list[Entry]:
        root = require_root(
            self.root, self.name,
            "Signalset 3 comes from Rami Khushaba's repository (Al-Timemy et al. 2016): "
            "<root>/A1_Force Exp/Th_low/A1_Th_low_t1.mat ...",
        )
        names = dict(CLASSES)
        entries = []
        pattern = "A*_Force Exp/*_*/A*_*_*_t*.mat"
        unmatched = sorted(str(p.relative_to(root)) for p in root.glob("*/*/*")
                           if p.suffix.lower() == ".mat" and not p.match(pattern))
        for path in root.glob(pattern):
            match = _FILE.match(path.name)
            if match is None or match.group(2) not in names:
                unmatched.append(str(path.relative_to(root)))
                continue
            subject, code, force, k = match.groups()
            entries.append(
                Entry(subject, code, names[code], force, k, str(path),
                      partial(read_trial_mat, path, f"t{k}"))
            )
        if not entries:
            raise DataError(
                f"dataset {self.name!r}: no files matched '{pattern}' under {root}"
            )
        if unmatched:  # a copy, a renamed folder or a capitalised name: say what is left out
            warnings.warn(f"dataset {self.name!r}: {len(unmatched)} .mat file(s) under {root} do "
                          "not match <A s>_Force Exp/<class>_<force>/A<s>_<class>_<force>_t<k>"
                          f".mat with a known class and are left out: {unmatched[:3]}",
                          stacklevel=2)
        codes = [c for c, _ in CLASSES]
        # Subject, then the paper's class order, force order and trial number.
        return sorted(entries, key=lambda e: (natural_key(e.subject), codes.index(e.code),
                                              FORCES.index(e.force), int(e.trial)))


def write_signalset3_layout(recordings, root: str | Path) -> list[Path]:
    """Write recordings as signalset-3 ``.mat`` files under ``root`` (for fixtures and export).

    Each recording's ``code`` must be a signalset-3 class code, ``force`` one of
    ``low|med|high``, ``subject`` like ``A1`` and ``trial`` an integer string.
    """
    root = Path(root)
    written = []
    for rec in recordings:
        folder = root / f"{rec.subject}_Force Exp" / f"{rec.code}_{rec.force}"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{rec.subject}_{rec.code}_{rec.force}_t{rec.trial}.mat"
        scipy.io.savemat(path, {f"t{rec.trial}": rec.signal})
        written.append(path)
    return written
