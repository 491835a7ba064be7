"""One training's kept epoch (ctxnet.models.callbacks.BestWeights: its tie rules) and its
early-stopping split and metric (val_split, ctxnet.models.training.early_stopping_split)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from ctxnet.models.callbacks import ACC_TIES, BestWeights


def kept_epoch(metrics: list[dict], monitor: str, ties: str = "later") -> int:
    """Run BestWeights over epochs with these metrics; the epoch whose weights it keeps."""
    callback, network = BestWeights(monitor, ties), torch.nn.Linear(1, 1)
    module = SimpleNamespace(network=network, epoch_metrics={})
    for epoch, values in enumerate(metrics):
        module.epoch_metrics = values
        with torch.no_grad():
            network.weight.fill_(epoch)  # so the restored weights say which epoch they are
        callback.on_train_epoch_end(SimpleNamespace(current_epoch=epoch), module)
    callback.on_fit_end(None, module)
    assert int(network.weight.item()) == callback.best_epoch
    return callback.best_epoch


epochs = st.lists(st.tuples(st.sampled_from([0.5, 0.75, 1.0]),
                            st.sampled_from([0.1, 0.2, 0.3])), min_size=1, max_size=12)


@settings(deadline=None)
@given(epochs)
def test_accuracy_ties_go_to_the_later_epoch_or_to_the_lower_loss(values):
    metrics = [{"val_acc": acc, "val_loss": loss} for acc, loss in values]
    acc, loss = np.array(values).T
    tied = np.flatnonzero(acc == acc.max())
    assert kept_epoch(metrics, "val_acc", "later") == tied[-1]
    lowest = tied[loss[tied] == loss[tied].min()]
    assert kept_epoch(metrics, "val_acc", "val_loss") == lowest[-1]
    first_lowest = np.flatnonzero(loss == loss.min())[0]  # the loss rule ignores acc_ties
    assert all(kept_epoch(metrics, "val_loss", ties) == first_lowest for ties in ACC_TIES)


def test_the_tie_rule_changes_the_kept_epoch_where_a_later_tie_is_more_confident():
    metrics = [{"val_acc": 0.9, "val_loss": 0.4}, {"val_acc": 1.0, "val_loss": 0.2},
               {"val_acc": 1.0, "val_loss": 0.5}]
    assert (kept_epoch(metrics, "val_acc"), kept_epoch(metrics, "val_acc", "val_loss")) == (2, 1)


def test_an_unknown_tie_rule_is_refused():
    from ctxnet.models import CtxNetClassifier

    with pytest.raises(ValueError,
                       match=r"model.acc_ties='earlier': must be one of \['later', 'val_loss'\]"):
        CtxNetClassifier(acc_ties="earlier").check_settings()
    with pytest.raises(ValueError, match=r"acc_ties must be one of"):
        BestWeights("val_acc", "earlier")


def test_a_window_split_under_groups_trains_as_without_groups():
    from ctxnet.data import SyntheticEMG
    from ctxnet.features import TimeDomainFeatures
    from ctxnet.models import CtxNetClassifier

    w = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=2, seed=2).windows()
    X, y, groups = TimeDomainFeatures().fit_transform(w.X), w.y, w.repetition

    def fit(val_split, groups=None):
        clf = CtxNetClassifier(encoder_params={"hidden": [16]}, max_epochs=12, batch_size=16,
                               binding="plain", monitor="auto", val_split=val_split)
        return clf.fit(X, y, groups=groups)

    def weights(clf):
        return clf.network_.state_dict()

    windows, alone = fit("windows", groups), fit("repetitions")
    assert all(torch.equal(w, weights(alone)[k]) for k, w in weights(windows).items())
    assert windows.best_epoch_ == alone.best_epoch_
    held_out = fit("repetitions", groups)  # the default split differs: the test can fail
    assert not all(torch.equal(w, weights(held_out)[k]) for k, w in weights(windows).items())
    with pytest.raises(ValueError,
                       match=r"model.val_split='groups': must be one of \['repetitions', "):
        CtxNetClassifier(val_split="groups").check_settings()


@settings(max_examples=80, deadline=None)
@given(labels=st.lists(st.integers(0, 5), min_size=1, max_size=30),
       val_split=st.sampled_from(["repetitions", "windows", "auto"]),
       monitor=st.sampled_from(["val_loss", "val_acc", "auto"]), grouped=st.booleans())
def test_the_early_stopping_split_holds_out_repetitions_only_where_enough_are_held(
        labels, val_split, monitor, grouped):
    from ctxnet.models.training import early_stopping_split

    groups = np.asarray(labels) if grouped else None
    split, watched = early_stopping_split(val_split, monitor, groups)
    n_repetitions = len(set(labels)) if grouped else 0
    # The rule written out: auto holds repetitions out from three on; its metric then goes
    # by the fit (val_acc with groups), the other splits' by the split itself.
    held = grouped and (val_split == "repetitions" or (val_split == "auto" and n_repetitions >= 3))
    assert (split is groups) if held else (split is None)
    by_fit = {"repetitions": held, "windows": False, "auto": grouped}[val_split]
    assert watched == (monitor if monitor != "auto" else ("val_acc" if by_fit else "val_loss"))


def test_auto_split_trains_as_a_window_split_on_two_repetitions_and_keeps_val_acc(capsys):
    from ctxnet.data import SyntheticEMG
    from ctxnet.features import TimeDomainFeatures
    from ctxnet.models import CtxNetClassifier

    w = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=2, seed=2).windows()
    X, y, groups = TimeDomainFeatures().fit_transform(w.X), w.y, w.repetition
    assert np.unique(groups).size == 3

    def fit(X, y, groups, **params):
        clf = CtxNetClassifier(encoder_params={"hidden": [16]}, max_epochs=12, batch_size=16,
                               binding="plain", verbose=True, **params)
        return clf.fit(X, y, groups=groups).network_.state_dict()

    def same(a, b):
        return all(torch.equal(v, b[k]) for k, v in a.items())

    # Three repetitions: auto holds one out, as "repetitions" does.
    assert same(fit(X, y, groups, monitor="auto", val_split="auto"),
                fit(X, y, groups, monitor="auto", val_split="repetitions"))
    # Two: a window split (the weights of a fit without groups), watching val_acc since the
    # fit is repetition-wise ("windows" with monitor auto watches val_loss).
    two = groups != np.unique(groups)[-1]
    X2, y2, g2 = X[two], y[two], groups[two]
    capsys.readouterr()
    auto = fit(X2, y2, g2, monitor="auto", val_split="auto")
    assert "best val_acc" in capsys.readouterr().out
    fit(X2, y2, g2, monitor="auto", val_split="windows")
    assert "best val_loss" in capsys.readouterr().out
    assert same(auto, fit(X2, y2, None, monitor="val_acc"))
    assert not same(auto, fit(X2, y2, g2, monitor="auto", val_split="repetitions"))


def test_the_auto_split_option_is_ctxnet_auto_with_val_split_auto():
    from tests.test_ctxnet_training_data import composed_ctxnet

    auto, _ = composed_ctxnet("ctxnet_auto")
    node, clf = composed_ctxnet("ctxnet_auto_split")
    assert {k for k in node if node[k] != auto[k]} == {"val_split"}
    assert clf.val_split == "auto" and clf.monitor == "auto"
