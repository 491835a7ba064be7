"""Checkpoints that cannot be used: every one names its file and what it should be, and no
message advises the unsafe ``weights_only=False``."""

from __future__ import annotations

import warnings

import joblib
import numpy as np
import pytest
import torch

from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures
from ctxnet.models import CheckpointError, CtxNetClassifier
from tests.conftest import CONF

MLP = {"hidden": [16], "dropout": 0.0, "input_dropout": 0.0}


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    windows = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2).windows()
    X, y = DWTFeatures().fit_transform(windows.X), windows.y
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    clf = CtxNetClassifier(structure=structure, binding="plain", encoder_params=MLP,
                           max_epochs=1, batch_size=32).fit(X, y)
    path = clf.save(tmp_path_factory.mktemp("ckpt") / "model.ckpt")
    return clf, path, X, y


def refused(path, match):
    with pytest.raises(CheckpointError, match=match) as info:
        CtxNetClassifier.load(path)
    message = str(info.value)
    assert str(path) in message and "weights_only" not in message
    assert len(message.splitlines()) == 1
    return message


def test_a_missing_or_empty_file_is_named(tmp_path):
    refused(tmp_path / "none.ckpt", r"none\.ckpt: no such file; expected a CtxNetClassifier")
    (tmp_path / "empty.ckpt").write_bytes(b"")
    refused(tmp_path / "empty.ckpt", r"empty\.ckpt: empty file \(0 bytes\)")


@pytest.mark.parametrize("keep", [0.5, 0.9, 0.02])
def test_a_truncated_checkpoint_is_named(fitted, tmp_path, keep):
    data = fitted[1].read_bytes()
    cut = tmp_path / "cut.ckpt"
    cut.write_bytes(data[:max(1, int(len(data) * keep))])
    refused(cut, r"cut\.ckpt: unreadable \(\w+; truncated or not a torch file\)")


@pytest.mark.parametrize("content", [b"hello world\n", b"\x80\x02stray bytes"])
def test_a_file_that_is_no_checkpoint_at_all_is_named(tmp_path, content):
    """A text file or stray bytes: the legacy unpickler raised a bare KeyError or
    IndexError."""
    (tmp_path / "notes.ckpt").write_bytes(content)
    refused(tmp_path / "notes.ckpt", r"notes\.ckpt: unreadable \(\w+; truncated or not a torch")


def test_a_pickle_is_refused_without_advising_an_unsafe_load(fitted, tmp_path):
    joblib.dump(fitted[0], tmp_path / "model.joblib")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and without torch's warning about the protocol
        refused(tmp_path / "model.joblib", r"holds Python objects that a safe load refuses")


@pytest.mark.parametrize("blob, match", [
    ({"weights": torch.zeros(2)}, r"format None, not a CtxNetClassifier file"),
    ([1, 2, 3], r"format 'list', not a CtxNetClassifier file"),
])
def test_a_torch_file_of_another_kind_is_named(tmp_path, blob, match):
    torch.save(blob, tmp_path / "other.pt")
    refused(tmp_path / "other.pt", match)


def test_a_damaged_checkpoint_names_the_missing_key_or_the_misfit(fitted, tmp_path):
    blob = torch.load(fitted[1], weights_only=True)
    torch.save({k: v for k, v in blob.items() if k != "state_dict"}, tmp_path / "a.ckpt")
    refused(tmp_path / "a.ckpt", r"damaged ctxnet-classifier/4 file, key 'state_dict' missing")
    state = dict(blob["state_dict"])
    name = next(k for k in state if k.endswith("weight"))
    state[name] = torch.zeros(3, 3)
    torch.save({**blob, "state_dict": state}, tmp_path / "b.ckpt")
    refused(tmp_path / "b.ckpt", r"damaged ctxnet-classifier/4 file \(RuntimeError: ")


def test_a_checkpoint_gives_its_encoder_as_pretrained_weights(fitted):
    clf, path, X, y = fitted
    warm = CtxNetClassifier(structure=clf.structure, binding="plain", encoder_params=MLP,
                            max_epochs=0, pretrained_encoder=str(path)).fit(X, y)
    for key, value in clf.network_.encoder.state_dict().items():
        np.testing.assert_array_equal(warm.network_.encoder.state_dict()[key], value)


def test_pretrained_weights_of_another_encoder_are_named(fitted):
    clf, path, X, y = fitted
    other = CtxNetClassifier(structure=clf.structure, binding="plain",
                             encoder_params={"hidden": [8]}, max_epochs=0,
                             pretrained_encoder=str(path))
    with pytest.raises(CheckpointError, match=rf"pretrained_encoder={path}: does not fit "
                                              r"encoder 'mlp' \(RuntimeError: "):
        other.fit(X, y)


def test_an_interrupted_save_leaves_the_old_checkpoint_and_no_temporary_file(fitted, tmp_path,
                                                                            monkeypatch):
    import ctxnet.models.persistence as persistence

    clf, path, X, _ = fitted
    target = clf.save(tmp_path / "model.ckpt")
    before = target.read_bytes()

    def dies_half_way(obj, file):
        with open(file, "wb") as handle:
            handle.write(before[: len(before) // 2])
        raise KeyboardInterrupt

    monkeypatch.setattr(persistence.torch, "save", dies_half_way)
    with pytest.raises(KeyboardInterrupt):
        clf.save(target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.ckpt"]
    monkeypatch.undo()
    np.testing.assert_array_equal(CtxNetClassifier.load(target).predict(X), clf.predict(X))
