"""CtxNetClassifier: CtxNet as a scikit-learn estimator (the braindecode/skorch pattern).

One object is one row of ``X``: a DWT feature vector for ``encoder="mlp"``, a raw window
``(T, C)`` for ``cnn1d``/``tcn`` or for any encoder when the wrapper computes the features
itself (``features=``; :attr:`CtxNetClassifier.input_kind` tells which, before fitting).
Binding resolution and the box state machine (``reset``, ``decide``, ``apply``,
``decode``, ``state_``, the stateless ``predict``) come from
:class:`ctxnet.recognizers.BoxRecognizerMixin`, shared with
:class:`ctxnet.recognizers.ContextRecognizer`, so decoding and the online controller
behave identically for both recognizers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted, column_or_1d

from ctxnet.features import column_channels
from ctxnet.models.channelwise import NEEDS_FEATURES, check_electrode_features
from ctxnet.models.encoders import (
    COLUMN_CHANNELS,
    WINDOW_SHAPE,
    check_encoder,
    data_arguments,
    encoder_name,
    encoder_spec,
)
from ctxnet.models.expansion import check_expansion, check_labels, check_objects
from ctxnet.models.heads import box_masks, check_head
from ctxnet.models.input_settings import check_input_criterion, checked_inputs
from ctxnet.models.inputs import Candidate, check_window_last
from ctxnet.models.members import FinalMembersMixin, check_final_epochs, check_n_members
from ctxnet.models.network import box_weights, check_loss_weighting
from ctxnet.models.persistence import load_classifier, save_classifier
from ctxnet.models.prediction import BoxPredictionMixin
from ctxnet.models.selection import OCtxSelectionMixin
from ctxnet.models.settings import TrainSettings
from ctxnet.models.stages import TrainingStagesMixin
from ctxnet.models.training import network_stream, reproducible
from ctxnet.recognizers import BINDING_MODES, BoxRecognizerMixin, as_structure, check_class_range

_DEFAULTS = TrainSettings()  # the one set of training defaults
#: Why ``channel_dropout`` cannot train on feature vectors given as ``X``.
CHANNELS_UNKNOWN = ("model.channel_dropout needs the electrode of every input column: give "
                    "CtxNet raw windows and its extractor as model.features (e.g. features: "
                    "${features}), or set it to 0")


class CtxNetClassifier(OCtxSelectionMixin, FinalMembersMixin, TrainingStagesMixin,
                       BoxPredictionMixin, BoxRecognizerMixin, ClassifierMixin, BaseEstimator):
    """Shared encoder with masked per-box heads, trained jointly (see ``ctxnet.models``).

    Parameters
    ----------
    structure : BoxStructure, YAML path, mapping or None
        Needed for every binding mode but ``"plain"``.
    encoder : str, nn.Module class or partial
        A registered name (:mod:`ctxnet.models.encoders`: ``mlp``, ``cnn1d``, ``tcn``), or
        as braindecode's ``module=``, an ``nn.Module`` class (or ``functools.partial`` of
        one, e.g. from a Hydra ``_target_`` node with ``_partial_: true``) taking the
        object shape first and having an ``input_kind`` attribute.
    encoder_params : dict or None
        Further keyword arguments of the encoder.
    head : {"per_box", "shared"}
        One linear head per box, or one head seen through a mask per box.
    binding : "random", "optimised", "plain" or tuple
        ``"random"`` (RCtx): a feasible binding drawn with ``random_state``; ``"optimised"``
        (OCtx): chosen through a shared masked head (:mod:`ctxnet.models.octx`), then the
        final network is trained for it; ``"plain"``: one head over all classes (no
        context); a tuple: that binding.
    max_epochs, batch_size, lr, weight_decay : optimisation.
    optimizer, scheduler, callbacks : see :class:`ctxnet.models.TrainSettings`
        (default: AdamW (multi-tensor) with ``lr`` and ``weight_decay``, cosine annealing over
        ``max_epochs``, no extra Lightning callbacks).
    val_fraction : float
        Stratified share of the training data held out for early stopping.
    val_split : {"repetitions", "windows", "auto"}
        With ``groups``: the early-stopping split holds out whole repetitions, a share of
        windows, or (``"auto"``) repetitions where at least three train
        (:func:`ctxnet.models.training.early_stopping_split`; OCtx's inner folds stay so).
    patience : int or None
        Early-stopping patience in epochs (``None``: train ``max_epochs``).
    monitor : {"val_loss", "val_acc", "auto"}
        What early stopping and the kept (best) epoch go by, on the validation split;
        ``"auto"``: ``val_acc`` where the fit is repetition-wise, as
        :func:`ctxnet.models.callbacks.resolved_monitor` and ``val_split`` say.
    acc_ties : {"later", "val_loss"}
        Which of equally accurate epochs ``val_acc`` keeps: the later, or the one of lower
        ``val_loss`` (:class:`ctxnet.models.callbacks.BestWeights`).
    loss_weighting : "box", "window", "steps" or sequence of floats
        Weights of the boxes in the joint loss (:func:`ctxnet.models.network.box_weights`).
    log_scale : bool
        Log-transform strictly positive multi-decade features (e.g. the DWT MAV) before
        z-scoring (:class:`ctxnet.models.datamodule.Standardizer`); no effect on windows.
    noise, gain, channel_dropout, mixup, mixup_pairs, label_smoothing, smooth_val_loss,
    encoder_lr_scale, encoder_shrink, encoder_perturb, ema_epochs
        Training augmentation (never at prediction: input noise, gain jitter, electrodes
        dropped, which needs ``features`` or windows as ``X``, mixup with any window of the
        batch or one of the same class), label
        smoothing (and whether of the validation loss), the encoder's rate as a share of
        ``lr`` (0: frozen), shrink-and-perturb of pretrained encoder weights (1 and 0:
        off), a moving average of the weights (0: off): see
        :class:`ctxnet.models.TrainSettings`.
    features : scikit-learn transformer of windows, mapping of them, or None
        Compute the encoder's input features inside (e.g. ``DWTFeatures()`` or a
        ``FeatureUnion`` of DWT and time-domain features): ``X`` is then raw windows
        ``(n, T, C)``, which is what dense windows and signal augmentation need. A mapping
        ``{name: extractor}`` gives candidates that OCtx's inner validation chooses among
        (``binding="optimised"`` only; :mod:`ctxnet.models.inputs`); a candidate
        ``{"features": extractor, "mixup": 0.2}`` also changes training settings,
        ``{"features": extractor, "encoder_params": {"hidden": []}, "prune": False}`` the
        encoder (here a linear model) and trains all its selection folds;
        ``"validation": "repetitions"`` enters a candidate only where ``groups`` are given,
        ``"min_repetitions": 3`` only where every inner fold trains on three or more whole
        repetitions; ``"partner": True`` is never chosen, and its selection networks join
        every final ensemble.
    input_folds : int or None
        With candidate ``features``: compare them on the first ``input_folds`` of OCtx's
        selection folds only (None: all); the winner then trains its other folds, so its
        selection is the one it has alone (1 of 3: 4 selection trainings, not 6).
    input_criterion : {"sqcov", "nll", "auto"}
        With candidate ``features``: what ranks them, the best binding's mean inner SqCov
        or the negative log-likelihood of the true class on the selection's held-out
        windows (smoother; :mod:`ctxnet.models.inputs`); ``"auto"``: ``"nll"`` where an
        inner fold trains on fewer than three whole repetitions (``input_criterion_``).
    ensemble_inputs : bool or "inner"
        With candidate ``features``: the other candidates' selection networks join the final
        ensemble (re-masked, each reading its own features; no extra training); ``"inner"``:
        only if the joint ensemble's inner SqCov beats the winner's (then its binding).
    dense_step : int or None
        Training on dense windows (:func:`ctxnet.data.dense_windows`): a window starting
        every ``dense_step`` samples inside runs of touching training windows of one
        recording; ``fit`` then needs ``positions``. ``None``: the windows as given.
    augment : SignalAugment, dict or None
        Signal-domain augmentation (:class:`ctxnet.data.SignalAugment`) of the training
        windows, ``n_copies`` copies each; never applied at prediction.
    n_copies : int
        Augmented copies per training window (0: off).
    final_epochs : None, "selected" or int
        ``None``: the final network stops early on its ``val_fraction`` split.
        ``"selected"``: it trains on *all* training objects for a fixed number of epochs
        with the cosine schedule, the median best epoch of the selection trainings
        (OCtx's inner folds; other modes run one early-stopped training to find it);
        an int: that many epochs on all training objects.
    pretrained_encoder : dict, path or None
        Encoder weights to start from (e.g. :func:`ctxnet.models.pretrain.loso_pretrain`);
        a candidate input set may give its own (``features``, :mod:`ctxnet.models.inputs`).
    inner_folds : int or None
        OCtx selection: ``<= 1`` one validation split, ``k`` k-fold (k selection
        trainings); ``None``: the paper's 3 (the protocol passes its own).
    inner_per_repetition : bool
        OCtx selection where ``fit`` gets ``groups`` (repetition-wise splits): one inner
        fold per training repetition (leave-one-repetition-out; as many folds as the
        class with the fewest repetitions has) instead of ``inner_folds``; without
        groups (window CV) ``inner_folds`` as given. The folds used are ``inner_folds_``
        after the fit.
    n_repeats, max_exhaustive, search_params : OCtx's protocol and search settings.
    n_members : int
        Final networks trained (each with its own seed and validation split) and averaged
        in probability per box (:class:`ctxnet.models.network.Ensemble`); 1: one network.
    reuse_selection : bool
        OCtx: the selection networks (shared all-class heads) join the final ensemble,
        re-masked for the winning binding (:func:`ctxnet.models.network.remask`), at no
        extra training.
    trainer_params : dict or None
        Extra :class:`lightning.Trainer` arguments (``accelerator``, ``enable_progress_bar``...).
    log_dir : str or None
        Write CSV logs and Lightning checkpoints of every training stage there (default:
        silent, nothing written).
    verbose : bool or str
        Print one line per training stage (selection k/n, final...: epochs, best, seconds);
        a string is put before every line (e.g. the subject).
    random_state : int
        Seeds splits, folds, shuffling and the RCtx draw, and (where ``network_seed`` is
        None) the training's own random stream: initialisation, dropout, on-the-fly draws.
    network_seed : int or None
        Seeds the training's own random stream alone (weight initialisation, dropout, the
        draws of mixup, ``noise``, ``gain`` and ``channel_dropout``): the splits, folds,
        shuffling, dense windows, augmented copies and RCtx draw follow ``random_state``, so
        the same protocol with another ``network_seed`` shows the seed noise of the
        networks (:func:`ctxnet.models.training.network_stream`). None: ``random_state``.

    Attributes
    ----------
    binding_ : tuple or None (plain)
    bound_ : BoundStructure or None
    choice_ : BindingChoice or None (only for ``"optimised"``)
    network_ : CtxNetwork or Ensemble
        Takes raw objects (the standardisation fitted on the training split is inside).
    member_heads_ : list of str
        Head kind of every member (``per_box``/``shared``; selection members ``shared``).
    member_columns_ : list of (int, int) or None
        With ``ensemble_inputs`` or a partner: every member's block of feature columns
        (None: all).
    member_encoder_params_ : list of dict or None
        With a candidate's own ``encoder_params``: the encoder arguments each member
        changes over ``encoder_params`` (None: every member the estimator's encoder).
    history_ : list of dict, the final training's epochs (first member's)
    stage_histories_ : dict of str to list of dict
        Every training of the fit by stage (``select0``..., ``epochs``, ``final``...).
    final_epochs_ : int or None
        Epochs of the fixed-schedule final training (``None``: early stopping).
    features_ : fitted feature extractor or None
    column_channels_ : ndarray (C, F) of bool or None
        With ``encoder="channelwise"``: the electrode of every input column
        (:func:`ctxnet.features.column_channels` of ``features_``), kept for the checkpoint.
    input_choice_ : InputChoice or None
        With candidate ``features``: the chosen name and every candidate's inner SqCov.
    input_criterion_ : str or None
        With candidate ``features``: what ranked them, ``"sqcov"`` or ``"nll"`` (``"auto"``
        resolved for the fit).
    state_ : list of open boxes (the state machine), initial box first
    """

    binding_modes = (*BINDING_MODES, "plain")

    def __init__(self, structure=None, encoder="mlp", encoder_params=None, head="per_box",
                 binding="random", max_epochs=_DEFAULTS.max_epochs,
                 batch_size=_DEFAULTS.batch_size, lr=_DEFAULTS.lr,
                 weight_decay=_DEFAULTS.weight_decay, optimizer=_DEFAULTS.optimizer,
                 scheduler=_DEFAULTS.scheduler, callbacks=_DEFAULTS.callbacks,
                 val_fraction=_DEFAULTS.val_fraction, val_split=_DEFAULTS.val_split,
                 patience=_DEFAULTS.patience, monitor=_DEFAULTS.monitor,
                 acc_ties=_DEFAULTS.acc_ties, loss_weighting="box",
                 log_scale=_DEFAULTS.log_scale, noise=_DEFAULTS.noise, gain=_DEFAULTS.gain,
                 mixup=_DEFAULTS.mixup, mixup_pairs=_DEFAULTS.mixup_pairs,
                 encoder_lr_scale=_DEFAULTS.encoder_lr_scale,
                 encoder_shrink=_DEFAULTS.encoder_shrink,
                 encoder_perturb=_DEFAULTS.encoder_perturb,
                 ema_epochs=_DEFAULTS.ema_epochs, label_smoothing=_DEFAULTS.label_smoothing,
                 smooth_val_loss=_DEFAULTS.smooth_val_loss,
                 channel_dropout=_DEFAULTS.channel_dropout, features=None, dense_step=None,
                 augment=None, n_copies=0, input_folds=None, input_criterion="sqcov",
                 ensemble_inputs=False, final_epochs=None, pretrained_encoder=None,
                 inner_folds=None, inner_per_repetition=False, n_repeats=20,
                 max_exhaustive=5000, search_params=None, n_members=1, reuse_selection=True,
                 trainer_params=_DEFAULTS.trainer_params, log_dir=_DEFAULTS.log_dir,
                 verbose=False, random_state=0, network_seed=None):
        self.structure = structure
        self.encoder = encoder
        self.encoder_params = encoder_params
        self.head = head
        self.binding = binding
        self.max_epochs = max_epochs
        self.batch_size = batch_size
        self.lr = lr
        self.weight_decay = weight_decay
        self.optimizer = optimizer
        self.scheduler = scheduler
        self.callbacks = callbacks
        self.val_fraction = val_fraction
        self.val_split = val_split
        self.patience = patience
        self.monitor = monitor
        self.acc_ties = acc_ties
        self.loss_weighting = loss_weighting
        self.log_scale = log_scale
        self.noise = noise
        self.gain = gain
        self.mixup = mixup
        self.mixup_pairs = mixup_pairs
        self.encoder_lr_scale = encoder_lr_scale
        self.encoder_shrink = encoder_shrink
        self.encoder_perturb = encoder_perturb
        self.ema_epochs = ema_epochs
        self.label_smoothing = label_smoothing
        self.smooth_val_loss = smooth_val_loss
        self.channel_dropout = channel_dropout
        self.features = features
        self.dense_step = dense_step
        self.augment = augment
        self.n_copies = n_copies
        self.input_folds = input_folds
        self.input_criterion = input_criterion
        self.ensemble_inputs = ensemble_inputs
        self.final_epochs = final_epochs
        self.pretrained_encoder = pretrained_encoder
        self.inner_folds = inner_folds
        self.inner_per_repetition = inner_per_repetition
        self.n_repeats = n_repeats
        self.max_exhaustive = max_exhaustive
        self.search_params = search_params
        self.n_members = n_members
        self.reuse_selection = reuse_selection
        self.trainer_params = trainer_params
        self.log_dir = log_dir
        self.verbose = verbose
        self.random_state = random_state
        self.network_seed = network_seed

    @property
    def input_kind(self) -> str:
        """``"features"`` or ``"windows"``: what ``X`` must hold (encoder and ``features``)."""
        return "windows" if self.features is not None else encoder_spec(self.encoder).input_kind

    @property
    def uses_positions(self) -> bool:
        """Whether ``fit`` needs the windows' ``positions`` (dense training windows)."""
        return self.dense_step is not None

    @property
    def encoder_name(self) -> str:
        """Short name of the encoder for tables and titles (``mlp``, ``cnn1d``...)."""
        return encoder_name(self.encoder)

    # -- fitting ---------------------------------------------------------------------------
    def check_settings(self) -> TrainSettings:
        """The training settings, validated (raises ValueError naming the bad one)."""
        settings = self._settings(self.random_state if isinstance(self.random_state, int) else 0)
        if settings.channel_dropout and self.input_kind == "features":
            raise ValueError(CHANNELS_UNKNOWN)
        network_stream(0, self.network_seed)  # refuses a bad network_seed (the 0 is unused)
        self._resolve_inner_folds(None, None)  # refuses an inner_per_repetition that is no bool
        check_final_epochs(self.final_epochs)
        check_input_criterion(self.input_criterion, self.features)
        check_n_members(self.n_members)
        check_head(self.head)
        check_loss_weighting(self.loss_weighting)
        check_expansion(self.dense_step, self.augment, self.n_copies, self.input_kind)
        taken = data_arguments(self.encoder)
        if WINDOW_SHAPE in taken:
            check_window_last(self.features, self.encoder_name)
        if COLUMN_CHANNELS in taken and self.features is None:
            raise ValueError(NEEDS_FEATURES)
        return settings

    def fit(self, X, y, groups=None, positions=None):
        """Fit on ``X`` (features or windows, see :attr:`input_kind`) and classes ``y``.

        ``groups`` (each window's repetition) makes every split of the fit repetition-wise:
        OCtx's inner folds and (with ``val_split="repetitions"``, or ``"auto"`` where a
        training part holds three or more) the early-stopping validation split of every
        training.
        ``positions`` (``(n, 2)``: recording and first sample of each window,
        :meth:`ctxnet.data.Windows.positions`) is needed with ``dense_step``.
        """
        augment = check_expansion(self.dense_step, self.augment, self.n_copies, self.input_kind)
        X = check_objects(self, X, reset=True)
        y = check_labels(X, y)
        groups = None if groups is None else column_or_1d(groups)
        self._check_binding_mode()  # before the structure, which "plain" may lack
        check_encoder(self.encoder, self.encoder_params)
        self.inner_folds_ = self._resolve_inner_folds(y, groups)
        candidates, input_folds = checked_inputs(self, self.check_settings(),
                                                 max(1, self._inner_folds()), groups)
        if COLUMN_CHANNELS in data_arguments(self.encoder):
            check_electrode_features({name: c.extractor for name, c in candidates.items()}
                                     if candidates else {"": self.features}, X)
        plain = self.binding == "plain"
        structure = None if plain and self.structure is None else as_structure(self.structure)
        if structure is not None:
            check_class_range(y, structure)
        n_classes = structure.n_classes if structure is not None else int(y.max()) + 1
        # Before any training: a list of box weights of the wrong length is refused here.
        weights, per_box_mean = box_weights(self.loss_weighting, structure,
                                            1 if plain else len(structure.boxes))
        self.structure_, self.classes_ = structure, np.arange(n_classes)
        self._all_classes = box_masks([range(n_classes)], n_classes)
        seed = int(self.random_state)
        stream = network_stream(seed, self.network_seed)
        inputs, self.input_choice_ = (X, y, groups, positions, augment), None
        self.input_criterion_ = None  # with candidates: the criterion that ranked them
        self._other_inputs, self.member_columns_ = {}, None
        with reproducible(stream):  # Lightning's banners quiet: verbose prints our lines
            if candidates is None:
                self._prepare(inputs, Candidate(self.features))
                binding = self._resolve_binding(structure, X, y, groups=groups)
            else:
                binding = self._choose_inputs(candidates, structure, inputs, stream,
                                              input_folds)
            self._bind(structure, binding)
            masks = (self._all_classes if self.bound_ is None
                     else box_masks(self.bound_.box_classes, n_classes))
            self._fit_final(masks, weights, per_box_mean, seed)
        self.window_shape_ = tuple(int(s) for s in X.shape[1:])
        # The map the encoders were built with (the probe is column by column and seeded, so
        # the final extractor's, a union's included, is each training's), for the checkpoint.
        self.column_channels_ = (column_channels(self.features_, X) if COLUMN_CHANNELS
                                 in data_arguments(self.encoder) else None)
        self.input_shape_ = tuple(int(s) for s in (
            self._data.objects.shape[1:] if self.member_columns_ is None
            else (self.member_columns_[-1][1],)))
        for name in ("_selection_networks", "_all_classes", "_data", "_log_group",
                     "_other_inputs", "_overrides", "_encoder_init", "_encoder_overrides"):
            vars(self).pop(name, None)  # the fit's scaffolding, not fitted state
        self.n_features_in_ = int(np.prod(self.window_shape_))
        self.reset()
        return self

    # -- persistence -----------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write weights (input scaling included), binding and parameters to ``path``."""
        check_is_fitted(self, "network_")
        return save_classifier(self, path)

    @classmethod
    def load(cls, path) -> CtxNetClassifier:
        """Rebuild a fitted classifier written by :meth:`save` (identical predictions)."""
        return load_classifier(cls, path)

