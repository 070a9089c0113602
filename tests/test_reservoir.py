"""solar_gp.local.reservoir: a uniform sample of each model's pairs, of bounded size."""

import numpy as np
import pytest

from solar_gp.local.reservoir import PairReservoir


def offered_in_batches(reservoir, X, k, rng, batch):
    for start in range(0, X.shape[0], batch):
        reservoir = reservoir.offered(X[start : start + batch], -X[start : start + batch], k, rng)
    return reservoir


def test_a_reservoir_keeps_every_pair_until_full_then_its_size():
    rng = np.random.default_rng(0)
    empty = PairReservoir.empty(1, 1, size=4)
    first = empty.offered(np.arange(3.0)[:, None], np.zeros((3, 1)), 0, rng)
    assert empty.num_models == 0 and first.num_models == 1
    np.testing.assert_array_equal(PairReservoir.empty(1, 1, size=4, num_models=3).seen, [0, 0, 0])
    np.testing.assert_array_equal(first.pairs(0)[0][:, 0], [0, 1, 2])
    both = first.offered(np.full((2, 1), 9.0), np.ones((2, 1)), 1, rng)
    full = both.offered(np.arange(3.0, 10.0)[:, None], np.zeros((7, 1)), 0, rng)
    np.testing.assert_array_equal(full.seen, [10, 2])
    assert full.pairs(0)[0].shape == (4, 1) and set(full.pairs(0)[0][:, 0]) <= set(range(10))
    np.testing.assert_array_equal(full.pairs(1)[0][:, 0], [9.0, 9.0])
    np.testing.assert_array_equal(first.pairs(0)[0][:, 0], [0, 1, 2])  # unchanged by what followed
    assert full.pairs(5)[0].shape == (0, 1)
    with pytest.raises(ValueError, match="neither one of the reservoir's 2 nor the next"):
        full.offered(np.zeros((1, 1)), np.zeros((1, 1)), 3, rng)


@pytest.mark.parametrize("batch", [1, 5, 12])
def test_every_pair_is_kept_with_the_same_probability(batch):
    """Algorithm R: each of 12 pairs stays in a reservoir of 3 with probability 1/4, whatever the
    batches they come in (4000 draws: a standard error of 0.007)."""
    X = np.arange(12.0)[:, None]
    kept = np.zeros(12)
    rng = np.random.default_rng(batch)
    for _ in range(4000):
        reservoir = offered_in_batches(PairReservoir.empty(1, 1, size=3), X, 0, rng, batch)
        inputs, outputs = reservoir.pairs(0)
        np.testing.assert_array_equal(outputs, -inputs)
        kept[inputs[:, 0].astype(int)] += 1
    np.testing.assert_allclose(kept / 4000, 0.25, atol=0.03)


def test_a_reservoir_is_immutable_and_checked():
    reservoir = PairReservoir.empty(2, 1, size=2).offered(
        np.ones((3, 2)), np.ones((3, 1)), 0, np.random.default_rng(1)
    )
    with pytest.raises(ValueError):
        reservoir.inputs[0, 0] = 5.0
    with pytest.raises(ValueError, match="model indices below 1"):
        PairReservoir(np.ones((1, 2)), np.ones((1, 1)), [1], [1], 2)
    with pytest.raises(ValueError, match="more pairs of a model than it has seen"):
        PairReservoir(np.ones((2, 2)), np.ones((2, 1)), [0, 0], [1], 2)
    with pytest.raises(ValueError, match="2 inputs, 1 outputs and 2 owners"):
        PairReservoir(np.ones((2, 2)), np.ones((1, 1)), [0, 0], [2], 2)
    with pytest.raises(ValueError, match="finite"):
        PairReservoir(np.full((1, 2), np.nan), np.ones((1, 1)), [0], [1], 2)
    with pytest.raises(ValueError, match="size must be a positive integer"):
        PairReservoir.empty(2, 1, size=0)
