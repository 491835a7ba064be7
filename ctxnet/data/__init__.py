"""Data layer: every source gives the same recordings and windows.

Sources (each a Hydra config in ``conf/data/``): :class:`SyntheticEMG` (the embedded
default), :class:`Signalset3`, :class:`AuthorsCSV`, :class:`ContractionIntensity` and
:class:`FolderDataset`.
"""

from ctxnet.data.augment import SignalAugment
from ctxnet.data.authors_csv import AuthorsCSV
from ctxnet.data.contraction_intensity import ContractionIntensity
from ctxnet.data.dense import check_disjoint, dense_windows
from ctxnet.data.errors import DataError
from ctxnet.data.folder import FolderDataset
from ctxnet.data.io import atomic_path, atomic_write, current_umask, natural_key, save_png
from ctxnet.data.recording import Recording, Windows, cut_windows, ms_to_samples, window_recordings
from ctxnet.data.signalset3 import Signalset3, write_signalset3_layout
from ctxnet.data.source import Source
from ctxnet.data.splits import (
    CV_MODES,
    check_folds,
    kfold_splits,
    repetition_folds,
    stratified_split,
)
from ctxnet.data.synthetic import SyntheticEMG
from ctxnet.data.threedc import ThreeDC

__all__ = [
    "atomic_path",
    "atomic_write",
    "current_umask",
    "natural_key",
    "save_png",
    "AuthorsCSV",
    "ContractionIntensity",
    "DataError",
    "FolderDataset",
    "Recording",
    "SignalAugment",
    "Signalset3",
    "Source",
    "SyntheticEMG",
    "ThreeDC",
    "Windows",
    "cut_windows",
    "check_disjoint",
    "dense_windows",
    "ms_to_samples",
    "stratified_split",
    "CV_MODES",
    "check_folds",
    "kfold_splits",
    "repetition_folds",
    "window_recordings",
    "write_signalset3_layout",
]
