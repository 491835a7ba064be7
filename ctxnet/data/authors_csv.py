"""The paper authors' windowed CSV format (one window per file).

Layout: ``<root>/<class_label>/<k>.csv`` (``;`` delimiter, ``,`` decimal separator, no header,
rows = samples, columns = channels), optional ``<k>.dat`` timestamps, optional
``<root>/sample_rate.txt`` (an integer, 1000 when missing) and ``<root>/rejected/...``:
windows the recording operator rejected, which are never read.
"""

from __future__ import annotations

from functools import partial

from ctxnet.data.errors import DataError
from ctxnet.data.io import natural_key, read_csv_matrix
from ctxnet.data.source import Entry, Source, require_root


class AuthorsCSV(Source):
    """Reader of the authors' windowed CSV sets (e.g. ``A1_Force_Exp_low_windowed``).

    Each file is one window, so ``window_ms`` defaults to ``None`` (the whole file).
    The set is one subject, named by ``subject`` (default: the folder name).
    """

    name = "authors_csv"
    has_repetitions = False  # a file's number k counts windows, not repetitions

    def __init__(self, root=None, subject=None, window_ms=None, **selection):
        super().__init__(window_ms=window_ms, **selection)
        self.root = root
        self.subject = subject
        self._root = None

    def _resolved_root(self):
        if self._root is None:
            self._root = require_root(
                self.root, self.name,
                "It is the paper authors' windowed CSV format, e.g. their "
                "A<n>_Force_Exp_low_windowed copy of signalset 3.",
            )
        return self._root

    @property
    def fs(self) -> float:
        rate_file = self._resolved_root() / "sample_rate.txt"
        if not rate_file.exists():
            return 1000.0
        text = rate_file.read_text().strip()
        try:
            rate = float(int(text))
        except ValueError as exc:
            raise DataError(f"{rate_file}: expected an integer sampling rate, "
                            f"got {text!r}") from exc
        if rate <= 0:
            raise DataError(f"{rate_file}: the sampling rate must be a positive number of Hz, "
                            f"got {text!r}")
        return rate

    def class_catalogue(self):
        root = self._resolved_root()
        labels = [p.name for p in root.iterdir() if p.is_dir() and p.name != "rejected"
                  and not p.name.startswith(".")]  # .ipynb_checkpoints is no class
        return [(label, label) for label in sorted(labels, key=natural_key)]

    def index(self) -> list[Entry]:
        root = self._resolved_root()
        subject = str(self.subject or root.name)
        entries = []
        for code, name in self.class_catalogue():
            files = sorted((f for f in (root / code).iterdir()  # 4.CSV too
                            if f.is_file() and f.suffix.lower() == ".csv"),
                           key=lambda p: natural_key(p.name))
            entries += [
                Entry(subject, code, name, None, f.stem, str(f),
                      partial(read_csv_matrix, f, sep=";", decimal=","))
                for f in files
            ]
        if not entries:
            raise DataError(f"dataset {self.name!r}: no files matched <class>/<k>.csv under {root}")
        return entries
