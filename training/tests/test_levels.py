"""The per-action level sampler against docs/design.md (80 % linear, 20 % independent)."""
import pytest
import torch

from hdc_training.levels import independent_levels, linear_levels, sample_levels

N, TA = 16, 4
STEP = N // TA


def is_staircase(levels: torch.Tensor) -> torch.Tensor:
    """Rows of the form (i+1)·N/T_a − j with one j in 0..N/T_a−1."""
    j = STEP - levels[:, :1]
    expect = (torch.arange(TA) + 1) * STEP - j
    return (levels == expect).all(1) & (j >= 0).squeeze(1) & (j < STEP).squeeze(1)


def test_linear_levels_are_phase_shifted_staircases():
    g = torch.Generator().manual_seed(0)
    lv = linear_levels(40000, TA, N, g)
    assert lv.dtype == torch.int64 and lv.shape == (40000, TA)
    assert is_staircase(lv).all()
    assert lv.min() == 1 and lv.max() == N
    j = STEP - lv[:, 0]
    freq = torch.bincount(j, minlength=STEP).float() / len(j)
    assert torch.allclose(freq, torch.full((STEP,), 1.0 / STEP), atol=0.01)  # j ~ U{0..N/T_a-1}
    # j = 0 gives exactly the buffer at the start of a tick: [N/T_a, 2N/T_a, ..., N]
    assert torch.equal(lv[j == 0][0], torch.tensor([4, 8, 12, 16]))


def test_independent_levels_uniform_over_1_to_n():
    g = torch.Generator().manual_seed(1)
    lv = independent_levels(40000, TA, N, g)
    assert lv.min() == 1 and lv.max() == N
    for i in range(TA):
        freq = torch.bincount(lv[:, i], minlength=N + 1)[1:].float() / len(lv)
        assert torch.allclose(freq, torch.full((N,), 1.0 / N), atol=0.01)
    # independent across actions: the correlation between neighbours is ~0
    a, b = lv[:, 0].float(), lv[:, 1].float()
    corr = ((a - a.mean()) * (b - b.mean())).mean() / (a.std() * b.std())
    assert abs(corr) < 0.03
    assert is_staircase(lv).float().mean() < 0.01


def test_mixture_is_80_20():
    g = torch.Generator().manual_seed(2)
    lv = sample_levels(50000, TA, N, generator=g)
    # an independent row is a staircase with probability STEP / N^TA (~6e-5): negligible
    frac = is_staircase(lv).float().mean().item()
    assert frac == pytest.approx(0.8, abs=0.01)
    assert is_staircase(sample_levels(1000, TA, N, linear_fraction=1.0, generator=g)).all()
    assert is_staircase(sample_levels(1000, TA, N, linear_fraction=0.0, generator=g)).float().mean() < 0.01


def test_deterministic_in_generator_and_validates():
    a = sample_levels(64, TA, N, generator=torch.Generator().manual_seed(5))
    b = sample_levels(64, TA, N, generator=torch.Generator().manual_seed(5))
    assert torch.equal(a, b)
    with pytest.raises(ValueError, match="multiple"):
        sample_levels(4, 3, 16)
    with pytest.raises(ValueError, match="linear_fraction"):
        sample_levels(4, TA, N, linear_fraction=1.5)
