"""The 1-D correlation pyramid: closed-form values, and `alt` (row blocks, never the whole volume) == `reg`."""

import math

import torch

from clearstereo.model.corr import AltCorrBlock1D, CorrBlock1D


def _features(b=2, d=16, h=7, w=40, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(b, d, h, w, generator=g), torch.randn(b, d, h, w, generator=g)


def test_lookup_at_the_true_shift_reads_the_feature_norm():
    f1, _ = _features()
    shift = 3  # the right view sees the left's column x at x - shift
    f2 = torch.zeros_like(f1)
    f2[..., :-shift] = f1[..., shift:]
    x = (torch.arange(f1.shape[-1], dtype=torch.float32) - shift).expand(2, 1, 7, -1)
    out = CorrBlock1D(f1, f2, num_levels=1, radius=2)(x)
    centre = out[:, 2, :, shift:]  # tap dx = 0 at level 0
    expected = (f1 * f1).sum(1)[..., shift:] / math.sqrt(f1.shape[1])
    assert torch.allclose(centre, expected, rtol=1e-5, atol=1e-5)
    assert torch.all(out[:, :, :, :1].abs()[:, :2] == 0)  # taps left of column 0 are zero padding


def test_alt_in_uneven_row_blocks_equals_reg_with_gradients():
    f1, f2 = _features()
    g = torch.Generator().manual_seed(1)
    # Positions inside, between and outside the image, so zero padding and interpolation are both exercised.
    x = torch.arange(40, dtype=torch.float32).expand(2, 1, 7, -1) - 45 * torch.rand(2, 1, 7, 40, generator=g) + 5
    f1a, f2a = f1.clone().requires_grad_(), f2.clone().requires_grad_()
    f1b, f2b = f1.clone().requires_grad_(), f2.clone().requires_grad_()
    reg = CorrBlock1D(f1a, f2a)(x)
    alt_block = AltCorrBlock1D(f1b, f2b, block_bytes=3 * 2 * 40 * 40 * 4)  # 3 rows of 2 x 40 x 40 volume: 3 + 3 + 1
    assert alt_block.block_rows == 3
    alt = alt_block(x)
    assert reg.shape == alt.shape == (2, 36, 7, 40)
    assert torch.allclose(reg, alt, rtol=1e-5, atol=1e-5)
    w = torch.randn(reg.shape, generator=g)
    (reg * w).sum().backward()
    (alt * w).sum().backward()
    assert torch.allclose(f1a.grad, f1b.grad, rtol=1e-4, atol=1e-5)
    assert torch.allclose(f2a.grad, f2b.grad, rtol=1e-4, atol=1e-5)
