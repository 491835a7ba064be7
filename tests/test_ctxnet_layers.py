"""ctxnet.models.layers.Dropout: torch's dropout, with its mask drawn by ``rand`` (that every
encoder uses it: tests/test_ctxnet_models.py, test_every_encoder_maps_its_input_to_an_embedding)."""

from __future__ import annotations

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from ctxnet.models.layers import Dropout


@settings(max_examples=20, deadline=None)
@given(p=st.floats(0.01, 0.9), seed=st.integers(0, 2**16))
def test_dropout_keeps_each_element_with_probability_one_minus_p_scaled_by_its_inverse(p, seed):
    torch.manual_seed(seed)
    x = torch.rand(200, 500) + 0.5  # no zeros: a zero output means dropped
    out = Dropout(p).train()(x)
    kept = out != 0
    n = x.numel()
    share = kept.float().mean().item()
    assert abs(share - (1 - p)) < 5 * ((p * (1 - p) / n) ** 0.5)  # 5 sigma of a binomial
    assert torch.allclose(out[kept], x[kept] / (1 - p), rtol=1e-6)


def test_dropout_passes_the_input_unchanged_in_eval_mode_and_with_p_zero():
    x = torch.randn(8, 16)
    assert Dropout(0.3).eval()(x) is x
    assert Dropout(0.0).train()(x) is x
    assert torch.equal(Dropout(1.0).train()(x), torch.zeros_like(x))


def test_dropout_gradient_is_its_mask_and_the_same_seed_draws_the_same_mask():
    x = torch.randn(32, 64, requires_grad=True)
    torch.manual_seed(3)
    out = Dropout(0.25).train()(x)
    out.sum().backward()
    expected = (out.detach() != 0).float() / 0.75
    assert torch.allclose(x.grad, expected)
    torch.manual_seed(3)
    assert torch.equal(Dropout(0.25).train()(x), out)

