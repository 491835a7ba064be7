"""The Contraction Intensity dataset (Scheme & Englehart 2013), LibEMG's public copy.

Layout: ``<root>/S<s>/S<s>_<level>_C<c>_R<r>.csv``, comma separated, no header, 8 channels
at 1000 Hz, levels ``Light``, ``Medium``, ``Hard``, 4 repetitions, classes C1..C7.
"""

from __future__ import annotations

import re
from functools import partial

from ctxnet.data.errors import DataError
from ctxnet.data.io import natural_key, read_csv_matrix
from ctxnet.data.source import Entry, PublishedSource, require_root

CLASSES = [
    (1, "No Movement"),
    (2, "Wrist Flexion"),
    (3, "Wrist Extension"),
    (4, "Wrist Pronation"),
    (5, "Wrist Supination"),
    (6, "Chuck Grip"),
    (7, "Hand Open"),
]
LEVELS = ("Light", "Medium", "Hard")
_FILE = re.compile(r"^(S\d+)_([A-Za-z]+)_C(\d+)_R(\d+)\.csv$")


class ContractionIntensity(PublishedSource):
    """Reader of the Contraction Intensity dataset; see the module docstring for the layout.

    Parameters
    ----------
    root : str
        Folder holding ``S1`` .. ``S10``.
    **selection
        See :class:`ctxnet.data.source.Source`.
    """

    name = "contraction_intensity"
    default_forces = LEVELS
    sampling_rate = 1000.0
    catalogue = CLASSES
    rest_class = 1

    def index(self) -> list[Entry]:
        root = require_root(
            self.root,
            self.name,
            "It is LibEMG's public copy of the Contraction Intensity dataset "
            "(Scheme & Englehart 2013); CI keeps one at ../shared/data/contraction_intensity.",
        )
        names = dict(CLASSES)
        entries = []
        for path in sorted(root.glob("S*/S*_C*_R*.csv"), key=lambda p: natural_key(p.name)):
            match = _FILE.match(path.name)
            if match is None or int(match.group(3)) not in names:
                continue
            subject, level, code, rep = match.groups()
            entries.append(
                Entry(subject, int(code), names[int(code)], level, rep, str(path),
                      partial(read_csv_matrix, path))
            )
        if not entries:
            raise DataError(
                f"dataset {self.name!r}: no files matched S*/S*_<level>_C<c>_R<r>.csv under {root}"
            )
        return entries
