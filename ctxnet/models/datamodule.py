"""Data side of CtxNet training: standardisation and the LightningDataModule.

:class:`WindowDataModule` takes one training part (features ``(n, F)`` or raw windows
``(n, T, C)``), holds out a stratified inner validation split for early stopping and
fits the :class:`Standardizer` on the rest only: neither the validation split nor any
test object influences the scaling. The fitted statistics are copied into the network
(:class:`ctxnet.models.network.InputScaler`), which therefore takes raw objects.
"""

from __future__ import annotations

from dataclasses import dataclass

import lightning as L
import numpy as np
import torch
from torch.utils.data import BatchSampler, DataLoader, RandomSampler, TensorDataset

from ctxnet.data import stratified_split

#: The most validation objects scored in one batch; a larger split is scored in batches of
#: this size, its metrics then the batch-weighted means (boxes with per-batch means).
VAL_BATCH = 8192


@dataclass
class Standardizer:
    """Z-scoring fitted on training objects: per feature, or per channel for windows.

    With ``log_scale``, feature columns that are strictly positive on the training part and
    that the log makes more symmetric (smaller absolute skewness: amplitudes such as the
    DWT MAV, heavily right-skewed across force levels; not the SSC rates) are
    log-transformed before z-scoring; test values below a tenth of the training minimum
    are floored there. Windows are signed
    signals and are never log-transformed.

    Attributes
    ----------
    mean, scale : ndarray broadcasting against one object (``(F,)`` or ``(1, C)``)
    log_floor : ndarray (F,) or None
        Per column: the floor of the log transform, or 0 for columns left linear.
    """

    mean: np.ndarray
    scale: np.ndarray
    log_floor: np.ndarray | None = None

    @classmethod
    def fit(cls, X: np.ndarray, log_scale: bool = False) -> Standardizer:
        X = np.asarray(X, dtype=np.float64)
        log_floor = None
        if log_scale and X.ndim == 2:
            low = X.min(axis=0)
            positive = low > 0
            logs = np.log(np.where(positive, X, 1.0))
            logged = positive & (np.abs(_skew(logs)) < np.abs(_skew(X)))
            log_floor = np.where(logged, low / 10, 0.0)
            X = cls._log(X, log_floor)
        # Windows: statistics per channel over windows and time; features: per column.
        flat = X.reshape(-1, X.shape[-1])
        mean, scale = flat.mean(axis=0), flat.std(axis=0)
        if X.ndim == 3:
            mean, scale = mean[None, :], scale[None, :]
        # Constant columns stay constant (0) instead of dividing by zero.
        scale = np.where(scale > 0, scale, 1.0)
        return cls(mean, scale, log_floor)

    @staticmethod
    def _log(X: np.ndarray, floor: np.ndarray) -> np.ndarray:
        logged = floor > 0
        if not logged.any():
            return X
        X = X.copy()
        X[:, logged] = np.log(np.maximum(X[:, logged], floor[logged]))
        return X

    def transform(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if self.log_floor is not None:
            X = self._log(X, self.log_floor)
        return ((X - self.mean) / self.scale).astype(np.float32)


def _skew(X: np.ndarray) -> np.ndarray:
    """Sample skewness of every column (0 for constant columns)."""
    centred = X - X.mean(axis=0)
    std = centred.std(axis=0)
    return np.where(std > 0, (centred ** 3).mean(axis=0) / np.where(std > 0, std, 1.0) ** 3, 0.0)


class WindowDataModule(L.LightningDataModule):
    """One training part as a LightningDataModule.

    Parameters
    ----------
    X : ndarray (n, F) or (n, T, C)
    y : ndarray (n,)
    val_fraction : float
        Stratified share held out for early stopping (0: no validation).
    batch_size : int
    seed : int
        Seeds the split and the shuffling.
    log_scale : bool
        See :class:`Standardizer`.
    groups : array-like or None
        The windows' repetitions: whole repetitions are held out (repetition-wise).
    expand : callable or None
        ``expand(train_index) -> (objects, classes)``: the training objects made from the
        objects ``train_index`` of ``X`` only (dense windows, augmented copies), called
        after the validation split is drawn, so nothing of a validation object enters them;
        ``None``: ``X[train_index]`` as they are. Validation objects are never expanded.
    """

    def __init__(self, X, y, val_fraction=0.2, batch_size=64, seed=0, log_scale=False,
                 groups=None, expand=None):
        super().__init__()
        self.X, self.y = np.asarray(X), np.asarray(y, dtype=np.int64)
        self.val_fraction = val_fraction
        self.batch_size = int(batch_size)
        self.seed = int(seed)
        self.train_index, self.val_index = stratified_split(self.y, val_fraction, self.seed,
                                                            groups)
        if expand is None:
            self.train_X, self.train_y = self.X[self.train_index], self.y[self.train_index]
        else:
            self.train_X, self.train_y = expand(self.train_index)
        self.scaler = Standardizer.fit(self.train_X, log_scale)

    @staticmethod
    def _dataset(X, y) -> TensorDataset:
        # Raw objects: the network scales them itself (ctxnet.models.network.InputScaler).
        return TensorDataset(torch.from_numpy(np.asarray(X, dtype=np.float32)),
                             torch.from_numpy(np.asarray(y, dtype=np.int64)))

    def train_dataloader(self) -> DataLoader:
        n = len(self.train_y)
        generator = torch.Generator().manual_seed(self.seed)
        # BatchNorm cannot train on a last batch of one object: drop the ragged tail.
        batches = BatchSampler(RandomSampler(range(n), generator=generator), self.batch_size,
                               drop_last=n > self.batch_size)
        # A whole batch per index list (one tensor gather, no per-object collate), in the
        # order DataLoader(shuffle=True, generator=generator) draws: the same batches.
        return DataLoader(self._dataset(self.train_X, self.train_y), batch_size=None,
                          sampler=batches, generator=generator)

    def val_dataloader(self) -> DataLoader | list:
        """The early-stopping split in one batch (up to :data:`VAL_BATCH` objects), so that
        ``val_loss`` and ``val_acc`` are the joint loss and accuracy of the whole split:
        a batch-weighted mean of per-batch per-box means is not one where boxes differ."""
        if not len(self.val_index):
            return []
        return DataLoader(self._dataset(self.X[self.val_index], self.y[self.val_index]),
                          batch_size=max(self.batch_size, min(len(self.val_index), VAL_BATCH)))

    @property
    def has_validation(self) -> bool:
        return len(self.val_index) > 0
