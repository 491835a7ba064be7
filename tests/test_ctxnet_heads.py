"""A box can never predict outside its class set: property tests over random logits
(huge values, ties, NaN and +-inf) and random box structures, and the joint loss."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ctxnet.models.heads import (
    box_masks,
    build_head,
    joint_loss,
    mask_logits,
    masked_argmax,
    masked_log_softmax,
)
from tests.test_boxes_random import feasible_structures

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Everything a network (or a corrupted one) can output, ties included: a small value pool
# makes equal logits frequent.
LOGITS = st.one_of(
    st.floats(width=32, allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, -1.0, 3.4e38, -3.4e38, float("inf"), float("-inf"), float("nan")]),
)


@st.composite
def logits_and_masks(draw):
    n_classes = draw(st.integers(1, 12))
    n_boxes = draw(st.integers(1, 6))
    batch = draw(st.integers(1, 5))
    rows = [draw(st.lists(st.booleans(), min_size=n_classes, max_size=n_classes)
                 .filter(any)) for _ in range(n_boxes)]
    values = draw(st.lists(LOGITS, min_size=batch * n_boxes * n_classes,
                           max_size=batch * n_boxes * n_classes))
    logits = torch.tensor(values, dtype=torch.float32).view(batch, n_boxes, n_classes)
    return logits, torch.tensor(rows)


def check_inside(logits: torch.Tensor, masks: torch.Tensor) -> None:
    pred = masked_argmax(logits, masks)
    assert masks.expand(len(logits), -1, -1).gather(-1, pred.unsqueeze(-1)).all()
    proba = masked_log_softmax(logits, masks).exp()
    assert torch.isfinite(proba).all()
    assert (proba[~masks.expand_as(proba)] == 0).all()
    torch.testing.assert_close(proba.sum(-1), torch.ones(proba.shape[:-1]))


@SETTINGS
@given(logits_and_masks())
def test_masked_argmax_and_softmax_never_leave_the_box(data):
    logits, masks = data
    check_inside(logits, masks)


@SETTINGS
@given(logits_and_masks())
def test_ties_go_to_the_first_in_box_class(data):
    logits, masks = data
    flat = torch.zeros_like(logits)  # every class tied
    assert (masked_argmax(flat, masks) == masks.float().argmax(-1)).all()
    # Out-of-box classes above every in-box logit still lose.
    boosted = torch.where(masks, logits, torch.full_like(logits, float("inf")))
    check_inside(boosted, masks)


@SETTINGS
@given(feasible_structures(max_classes=7), st.data())
def test_heads_on_random_structures_stay_in_their_boxes(structure, data):
    binding = structure.sample_bindings(1, seed=data.draw(st.integers(0, 2**16)))[0]
    box_classes = structure.bind(binding).box_classes
    masks = box_masks(box_classes, structure.n_classes)
    kind = data.draw(st.sampled_from(["per_box", "shared"]))
    torch.manual_seed(data.draw(st.integers(0, 2**16)))
    head = build_head(kind, 4, masks)
    scale = data.draw(st.sampled_from([1.0, 1e20, 1e38]))
    with torch.no_grad():
        for p in head.parameters():
            p.mul_(scale)
        z = torch.randn(16, 4) * scale
        z[0] = float("inf")
        out = head(z)
    assert out.shape == (16, len(box_classes), structure.n_classes)
    pred = out.argmax(-1)
    for b, classes in enumerate(box_classes):
        assert set(pred[:, b].tolist()) <= set(classes)
        assert torch.isinf(out[:, b, [c for c in range(structure.n_classes)
                                      if c not in classes]]).all()
    check_inside(out, masks)


def test_mask_logits_is_minus_inf_outside_and_finite_inside():
    logits = torch.tensor([[float("nan"), float("inf"), -float("inf"), 5.0]])
    masks = torch.tensor([[True, True, True, False]])
    out = mask_logits(logits, masks)
    assert torch.isfinite(out[0, :3]).all() and out[0, 3] == float("-inf")
    assert masked_argmax(logits, masks).item() == 1


def test_box_masks_rejects_an_empty_box():
    with pytest.raises(ValueError, match="no class"):
        box_masks([(0, 1), ()], 3)


def test_joint_loss_counts_only_boxes_holding_the_class():
    masks = box_masks([(0, 1, 2), (0, 1), (2,)], 3)
    logits = torch.randn(6, 3, 3, requires_grad=True)
    y = torch.tensor([0, 1, 2, 0, 1, 2])
    weights = torch.ones(3)
    masked = mask_logits(logits, masks)
    loss = joint_loss(masked, y, masks, weights)
    assert torch.isfinite(loss)
    loss.backward()
    assert torch.isfinite(logits.grad).all()
    # Out-of-box logits get no gradient; box 2 (one class) contributes log(1) = 0.
    assert (logits.grad[:, ~masks] == 0).all()
    logp = torch.log_softmax(masked, -1)
    by_box = [-logp[:, 0].gather(1, y[:, None]).mean(),
              -logp[[0, 1, 3, 4], 1].gather(1, y[[0, 1, 3, 4], None]).mean(), 0.0]
    torch.testing.assert_close(loss, sum(by_box) / 3)
    pairs = joint_loss(masked, y, masks, weights, per_box_mean=False)
    expected = (-logp[:, 0].gather(1, y[:, None]).sum()
                - logp[[0, 1, 3, 4], 1].gather(1, y[[0, 1, 3, 4], None]).sum()) / (6 + 4 + 2)
    torch.testing.assert_close(pairs, expected)


def test_joint_loss_mixup_blends_the_targets_inside_each_box():
    masks = box_masks([(0, 1, 2), (0, 1), (2,)], 3)
    masked = mask_logits(torch.randn(6, 3, 3), masks)
    y = torch.tensor([0, 1, 2, 0, 1, 2])
    weights = torch.tensor([1.0, 2.0, 0.5])
    for per_box in (True, False):
        plain = joint_loss(masked, y, masks, weights, per_box)
        # A full share, or a partner of the same class, is the plain loss.
        for partner, share in ((y.flip(0), torch.ones(6)), (y, torch.rand(6))):
            torch.testing.assert_close(
                joint_loss(masked, y, masks, weights, per_box, (partner, share)), plain)
    # Window 0 (class 0) blended 0.7 with class 2, window 1 (class 1) 0.6 with class 0.
    masked, y = masked[:2], y[:2]
    partner, share = torch.tensor([2, 0]), torch.tensor([0.7, 0.6])
    nll = -torch.log_softmax(masked, -1)
    box0 = (0.7 * nll[0, 0, 0] + 0.3 * nll[0, 0, 2] + 0.6 * nll[1, 0, 1]
            + 0.4 * nll[1, 0, 0]) / 2.0
    box1 = (0.7 * nll[0, 1, 0] + 0.6 * nll[1, 1, 1] + 0.4 * nll[1, 1, 0]) / 1.7  # no class 2
    box2 = 0.3 * nll[0, 2, 2] / 0.3  # only window 0's share of class 2 is in box 2
    expected = (box0 + 2.0 * box1 + 0.5 * box2) / 3.5
    torch.testing.assert_close(
        joint_loss(masked, y, masks, weights, True, (partner, share)), expected)


def test_joint_loss_weights_boxes():
    masks = box_masks([(0, 1), (0, 1)], 2)
    masked = mask_logits(torch.tensor([[[2.0, 0.0], [0.0, 2.0]]]), masks)
    y = torch.tensor([0])
    only_first = joint_loss(masked, y, masks, torch.tensor([1.0, 0.0]))
    only_second = joint_loss(masked, y, masks, torch.tensor([0.0, 1.0]))
    assert only_first < only_second
    np.testing.assert_allclose(float(only_first), np.log1p(np.exp(-2.0)), rtol=1e-6)
