"""Cross-subject pretraining (beyond the paper): leave-one-subject-out (LOSO) encoders.

For a target subject the encoder is pretrained, with one plain head over all classes, on
the windows of *every other* subject and then fine-tuned on the target's training part
(``CtxNetClassifier(pretrained_encoder=...)``). The target's windows are removed before
anything else happens, so no window of the target, least of all of its test fold, is seen
by pretraining. Each other subject is standardised by its own statistics first, as the
target is later standardised by the statistics of its own training part: subjects then
meet the encoder on one common scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.base import clone

from ctxnet.models.datamodule import Standardizer
from ctxnet.models.wrapper import CtxNetClassifier


@dataclass
class Pretrained:
    """Result of :func:`loso_pretrain`.

    Attributes
    ----------
    encoder_state : dict
        ``state_dict`` of the encoder: pass it as ``pretrained_encoder``.
    classifier : CtxNetClassifier
        The plain network it was trained in (``history_`` for the curve).
    subjects : list of str
        The subjects it was trained on.
    """

    encoder_state: dict
    classifier: CtxNetClassifier
    subjects: list[str]


def standardize_per_subject(X: np.ndarray, subjects: np.ndarray, log_scale: bool) -> np.ndarray:
    """Every subject's objects z-scored (and log-scaled) by that subject's own statistics."""
    out = np.empty(X.shape, dtype=np.float32)
    for s in np.unique(subjects):
        rows = subjects == s
        out[rows] = Standardizer.fit(X[rows], log_scale).transform(X[rows])
    return out


#: CtxNetClassifier parameters of the fine-tune that the pretraining network ignores: the
#: binding and the final ensemble, the dense windows and augmented copies (the pool is
#: pretrained on its feature vectors), the candidates' choice and joint ensemble, the
#: fine-tune's encoder rate and warm start, and ``channel_dropout`` (it needs the electrodes
#: of the pool's columns).
FINE_TUNE_ONLY = ("structure", "binding", "n_members", "reuse_selection", "dense_step",
                  "augment", "n_copies", "final_epochs", "input_folds", "input_criterion",
                  "ensemble_inputs",
                  "encoder_lr_scale", "encoder_shrink", "encoder_perturb", "channel_dropout")


def pretraining_classifier(params: dict) -> CtxNetClassifier:
    """The unfitted plain network :func:`loso_pretrain` trains for a network's ``params``
    (the pretraining settings already over them): the :data:`FINE_TUNE_ONLY` keys and
    ``features`` dropped (the pool arrives as standardised feature vectors), so the jobs
    can check its settings before any data is read."""
    kept = {k: v for k, v in params.items()
            if k not in (*FINE_TUNE_ONLY, "features", "log_scale")}
    # Already on a common scale: the pooled z-scoring is close to the identity.
    return CtxNetClassifier(binding="plain", log_scale=False, **kept)


def loso_pretrain(X, y, subjects, target, **params) -> Pretrained:
    """Pretrain an encoder on every subject but ``target``.

    Parameters
    ----------
    X : ndarray (n, F) or (n, T, C)
        Objects of all subjects (the target's may be among them: they are dropped first).
    y : ndarray (n,)
    subjects : array-like (n,)
        Subject of every object.
    target : str
        The subject that must not be seen.
    **params
        CtxNetClassifier parameters (``encoder``, ``encoder_params``, ``max_epochs``...);
        one plain network is trained (the keys of :data:`FINE_TUNE_ONLY` are ignored:
        the fine-tune's binding, ensemble, rate and warm start are not the pretraining's,
        and the pool is pretrained on its feature vectors). With
        ``features`` (``X`` then raw windows) the pool's features are computed first;
        pretraining uses the windows as they are (no dense windows, no augmented copies)
        and early stopping. The other training settings (``mixup``, ``label_smoothing``,
        ``ema_epochs``...) hold for the pretraining too, unless ``pretrain`` overrides them.
    """
    subjects = np.asarray(subjects).astype(str)
    keep = subjects != str(target)
    if not keep.any():
        raise ValueError(f"LOSO pretraining for {target!r}: no other subject to pretrain on")
    X_pool, y_pool, s_pool = np.asarray(X)[keep], np.asarray(y)[keep], subjects[keep]
    features = params.get("features")
    if features is not None:
        X_pool = clone(features).fit_transform(X_pool)
    X_pool = standardize_per_subject(X_pool, s_pool, params.get("log_scale", True))
    clf = pretraining_classifier(params).fit(X_pool, y_pool)
    state = {k: v.clone() for k, v in clf.network_.encoder.state_dict().items()}
    return Pretrained(state, clf, sorted(set(s_pool.tolist())))
