"""The 3DC dataset (Cote-Allard et al. 2019), in the layout of its public repository.

Layout: ``<root>/Participant<p>/<split>/EMG/3dc_EMG_gesture_<rep>_<class>.txt``, comma
separated, no header, 10 integer columns (bipolar channels) at 1000 Hz, about 5 s per
file. ``<split>`` is ``train`` (first half of the session) or ``test`` (second half), with
repetitions 0-3 in each: here they are numbered 1-8 across the two halves (``train``
0-3 -> 1-4, ``test`` 0-3 -> 5-8), the window's trial. Classes 0-10 (0 no motion .. 10
pinch grip). IMU folders, if present, are ignored. Subjects are ``P1`` ... (numbers are
accepted too).
"""

from __future__ import annotations

import re
import warnings
from functools import partial

import numpy as np

from ctxnet.data.errors import DataError
from ctxnet.data.io import natural_key, read_csv_matrix
from ctxnet.data.recording import ms_to_samples
from ctxnet.data.source import Entry, PublishedSource, require_root

CLASSES = [
    (0, "No Motion"),
    (1, "Radial Deviation"),
    (2, "Wrist Flexion"),
    (3, "Ulnar Deviation"),
    (4, "Wrist Extension"),
    (5, "Supination"),
    (6, "Pronation"),
    (7, "Power Grip"),
    (8, "Open Hand"),
    (9, "Chuck Grip"),
    (10, "Pinch Grip"),
]
SPLITS = {"train": 0, "test": 4}  # repetitions 0-3 of each half -> 1-4 and 5-8
N_CHANNELS = 10
_PARTICIPANT = re.compile(r"^Participant(\d+)$")
_FILE = re.compile(r"^3dc_EMG_gesture_(\d+)_(\d+)\.txt$")


def read_3dc_file(path) -> np.ndarray:
    """One recording (samples x 10 channels); a wrong column count names the file."""
    signal = read_csv_matrix(path)
    if signal.shape[1] != N_CHANNELS:
        raise DataError(f"{path}: {signal.shape[1]} columns, but 3DC recordings have "
                        f"{N_CHANNELS} (one per channel); is this a 3DC EMG file?")
    return signal


class ThreeDC(PublishedSource):
    """Reader of the 3DC dataset; see the module docstring for the layout.

    Parameters
    ----------
    root : str
        Folder holding ``Participant1`` ... (a clone of the dataset's repository).
    **selection
        See :class:`ctxnet.data.source.Source`; ``n_channels`` defaults to all 10.
    """

    name = "threedc"
    sampling_rate = 1000.0
    catalogue = CLASSES
    rest_class = 0

    def __init__(self, root=None, n_channels=N_CHANNELS, **selection):
        super().__init__(root, n_channels=n_channels, **selection)

    def index(self) -> list[Entry]:
        root = require_root(
            self.root, self.name,
            "It is the public 3DC dataset (Cote-Allard et al. 2019) in its upstream layout "
            "Participant<p>/{train,test}/EMG/; CI keeps one at ../shared/data/3dc "
            "(or set CTXNET_3DC).",
        )
        names = dict(CLASSES)
        folders = sorted((p for p in root.iterdir() if p.is_dir() and _PARTICIPANT.match(p.name)),
                         key=lambda p: natural_key(p.name))
        if not folders:
            raise DataError(f"dataset {self.name!r}: no Participant<p> folder under {root}")
        entries = []
        for folder in folders:
            subject = f"P{_PARTICIPANT.match(folder.name).group(1)}"
            found = []
            for split, offset in SPLITS.items():
                for path in sorted((folder / split / "EMG").glob("3dc_EMG_gesture_*_*.txt"),
                                   key=lambda p: natural_key(p.name)):
                    match = _FILE.match(path.name)
                    if match is None or int(match.group(2)) not in names:
                        continue
                    rep, code = int(match.group(1)), int(match.group(2))
                    found.append(Entry(subject, code, names[code], None, str(offset + rep + 1),
                                       str(path), partial(read_3dc_file, path)))
            if not found:
                raise DataError(f"dataset {self.name!r}: {folder} holds no "
                                "{train,test}/EMG/3dc_EMG_gesture_<rep>_<class>.txt file")
            entries += found
        return entries

    def selected_entries(self):
        entries, labels, names = super().selected_entries()
        # Every participant must have every selected class: the protocol needs them all.
        have = {(e.subject, labels[i]) for i, e in enumerate(entries)}
        for subject in dict.fromkeys(e.subject for e in entries):
            missing = [names[c] for c in range(len(names)) if (subject, c) not in have]
            if missing:
                raise DataError(f"dataset {self.name!r}: participant {subject} has no recording "
                                f"of class(es) {missing} (under {self.root}/Participant"
                                f"{subject[1:]}); drop them from data.classes or the "
                                "participant from subjects")
        return entries, labels, names

    def recordings(self):
        """Recordings shorter than one window are left out, each with a warning.

        The public copy holds a few truncated files (participant 1, ``train`` repetition
        3 of supination has 362 samples); the protocol keeps the other repetitions.
        """
        recs, labels, names = super().recordings()
        if self.window_ms is None:
            return recs, labels, names
        window = ms_to_samples(self.window_ms, self.fs)
        keep = [i for i, r in enumerate(recs) if r.n_samples >= window]
        for i in sorted(set(range(len(recs))) - set(keep)):
            warnings.warn(f"{recs[i].origin}: {recs[i].n_samples} samples, shorter than one "
                          f"window ({window}); left out", stacklevel=2)
        return [recs[i] for i in keep], [labels[i] for i in keep], names
