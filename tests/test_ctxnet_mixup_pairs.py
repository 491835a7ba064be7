"""Mixup within a class (``mixup_pairs="same_class"``): whom a window is blended with, that
the targets stay as they are, that ``"any"`` is the mixup of before, and what is refused."""

from __future__ import annotations

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from ctxnet.models import CtxNetClassifier
from ctxnet.models.heads import box_masks
from ctxnet.models.lightning import CtxNetModule, same_class_partners
from ctxnet.models.network import build_network


@settings(deadline=None, max_examples=50)
@given(st.lists(st.integers(0, 5), min_size=1, max_size=40), st.integers(0, 2**31 - 1))
def test_partners_are_a_permutation_within_every_class(labels, seed):
    torch.manual_seed(seed)
    y = torch.tensor(labels)
    partners = same_class_partners(y)
    assert sorted(partners.tolist()) == list(range(len(y)))
    assert torch.equal(y[partners], y)


def module(pairs: str, mixup: float = 1.0) -> CtxNetModule:
    masks = box_masks([range(6), [0, 1, 2]], 6)
    network = build_network("mlp", {"hidden": [4]}, (3,), "per_box", masks)
    return CtxNetModule(network, torch.ones(len(masks)), mixup=mixup, mixup_pairs=pairs)


def test_a_window_is_blended_only_with_its_own_class_and_keeps_its_targets():
    """Every input row holds its class as values: a blend inside the class leaves it so."""
    y = torch.tensor([0, 0, 1, 1, 1, 2, 3, 3, 4, 5, 5, 5] * 4)
    x = y[:, None].float().repeat(1, 3)
    within, anyone = module("same_class"), module("any")
    torch.manual_seed(0)
    augment, mixed = within._mixup(y)
    assert mixed is None  # the loss takes the window's own targets
    assert torch.allclose(augment(x), x)
    torch.manual_seed(0)
    augment, mixed = anyone._mixup(y)
    assert mixed is not None and not torch.allclose(augment(x), x)


def test_any_blends_as_the_mixup_of_before():
    """The same draws in the same order: Beta shares, then one permutation of the batch."""
    y = torch.arange(16) % 6
    x = torch.randn(16, 3)
    blend = module("any", 0.4)
    torch.manual_seed(5)
    augment, (partner_y, share) = blend._mixup(y)
    blended = augment(x)
    torch.manual_seed(5)
    u = torch.distributions.Beta(0.4, 0.4).sample((16,))
    expected_share = torch.maximum(u, 1.0 - u)
    partner = torch.randperm(16)
    assert torch.equal(share, expected_share) and torch.equal(partner_y, y[partner])
    assert torch.allclose(blended, expected_share[:, None] * x
                          + (1 - expected_share[:, None]) * x[partner])


@pytest.mark.parametrize("params, message", [
    ({"mixup_pairs": "same_class"},
     r"^model.mixup_pairs='same_class': must be 'any' where mixup is 0 \(nothing is blended; "
     r"a candidate input set that blends takes its own, features.<name>.mixup_pairs\)"),
    ({"mixup": 0.2, "mixup_pairs": "class"},
     r"^model.mixup_pairs='class': must be one of \['any', 'same_class'\]$"),
    ({"mixup": -1.0, "mixup_pairs": "same_class"}, r"^model.mixup=-1.0: must be >= 0"),
])
def test_a_pairing_that_blends_nothing_or_is_unknown_is_refused(params, message):
    with pytest.raises(ValueError, match=message):
        CtxNetClassifier(**params).check_settings()


def test_the_estimator_hands_the_pairing_to_every_training():
    import numpy as np

    read = CtxNetClassifier(mixup=1.0, mixup_pairs="same_class").check_settings()
    assert (read.mixup, read.mixup_pairs) == (1.0, "same_class")
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(60, 5)).astype(np.float32), np.arange(60) % 6
    params = {"binding": "plain", "encoder_params": {"hidden": [8]}, "max_epochs": 2,
              "patience": None, "batch_size": 16, "mixup": 1.0}
    fits = {pairs: CtxNetClassifier(**params, mixup_pairs=pairs).fit(X, y)
            for pairs in ("any", "same_class")}
    weights = {k: v.network_.state_dict() for k, v in fits.items()}
    assert any(not torch.equal(weights["any"][k], weights["same_class"][k])
               for k in weights["any"])
