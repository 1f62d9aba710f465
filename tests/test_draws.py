"""``engine.draws``: the resets' uniform draws are numpy's ``Generator.uniform`` bit for bit
and leave the generator where numpy's would (the golden episodes depend on it)."""

import numpy as np
import pytest

from diffdrive_gym.engine import draws

BOUNDS = [(-0.5, 0.5), (0.9, 1.1), (0.0, 1.0), (-np.pi, np.pi), (2.0, 2.0),
          (1e-9, 1e9), (-7.25, -7.0)]


@pytest.mark.parametrize("seed", range(20))
def test_uniform_is_numpys_bit_for_bit(seed: int) -> None:
    ours, numpys = np.random.default_rng(seed), np.random.default_rng(seed)
    for low, high in BOUNDS * 5:
        value = draws.uniform(ours, low, high)
        expected = numpys.uniform(low, high)
        assert value == expected and type(value) is float
    assert ours.bit_generator.state == numpys.bit_generator.state


@pytest.mark.parametrize("seed", range(20))
def test_uniform_pair_is_numpys_bit_for_bit(seed: int) -> None:
    ours, numpys = np.random.default_rng(seed), np.random.default_rng(seed)
    for low, high in BOUNDS * 5:
        pair = draws.uniform_pair(ours, low, high)
        expected = numpys.uniform(low, high, size=2)
        assert pair.shape == (2,) and pair.dtype == np.float64
        np.testing.assert_array_equal(pair, expected)
        # interleaved with the integer draws a reset also makes (their 32-bit buffer)
        assert ours.integers(0, 2) == numpys.integers(0, 2)
    assert ours.bit_generator.state == numpys.bit_generator.state
