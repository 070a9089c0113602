"""Tests for the eq. (11) proximity and the w_gen partition rule."""

import dataclasses
import logging

import numpy as np
import pytest

from solar_gp.local.partition import DROPPED, UNOPENED, Partition, log_proximity, proximity

W1 = np.ones(1)
W_JOIN_WITHIN_ONE = np.exp(-0.5)  # in 1-D with W = 1: join iff |x - c| <= 1


def test_proximity_matches_eq_11():
    rng = np.random.default_rng(0)
    X, centers, W = rng.normal(size=(5, 3)), rng.normal(size=(4, 3)), rng.uniform(0.5, 2.0, size=3)
    expected = np.array([[np.exp(-0.5 * (x - c) @ np.diag(W) @ (x - c)) for c in centers] for x in X])
    np.testing.assert_allclose(proximity(X, centers, W), expected, rtol=1e-13)
    np.testing.assert_allclose(log_proximity(X, centers, W), np.log(expected), rtol=1e-13)


def test_log_proximity_distinguishes_far_centers():
    centers = np.array([[100.0], [200.0]])
    assert np.all(proximity(np.zeros((1, 1)), centers, W1) == 0.0)
    log_w = log_proximity(np.zeros((1, 1)), centers, W1)
    np.testing.assert_allclose(log_w, [[-5000.0, -20000.0]])


def test_near_pair_joins_and_far_pair_opens():
    labels, part = Partition.empty(1).assign([[0.0], [0.5], [3.0]], W1, W_JOIN_WITHIN_ONE)
    np.testing.assert_array_equal(labels, [0, 0, 1])
    np.testing.assert_array_equal(part.counts, [2, 1])
    np.testing.assert_allclose(part.centers, [[0.25], [3.0]])


def test_pairs_are_processed_in_order_with_updated_centers():
    # 1.4 is 1.4 from the first input but 0.95 from the center after 0.9 joined: it joins too
    labels, part = Partition.empty(1).assign([[0.0], [0.9], [1.4]], W1, W_JOIN_WITHIN_ONE)
    np.testing.assert_array_equal(labels, [0, 0, 0])
    np.testing.assert_allclose(part.centers, [[2.3 / 3]], rtol=1e-15)


def test_pair_joins_the_model_of_largest_proximity():
    part = Partition(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([1, 1]))
    labels, _ = part.assign([[0.7, 0.0], [0.2, 0.1]], np.ones(2), 0.1)
    np.testing.assert_array_equal(labels, [1, 0])


@pytest.mark.parametrize("seed", [0, 1])
def test_centers_are_running_means_of_their_pairs(seed):
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal(size=(30, 2)), rng.normal(size=(30, 2)) + 50.0])
    rng.shuffle(X)
    first, second = X[:25], X[25:]
    labels1, part1 = Partition.empty(2).assign(first, np.ones(2), 1e-20)
    labels2, part2 = part1.assign(second, np.ones(2), 1e-20)
    labels = np.concatenate([labels1, labels2])
    assert part2.num_models == 2
    for k in range(2):
        np.testing.assert_allclose(part2.centers[k], X[labels == k].mean(axis=0), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(part2.counts, np.bincount(labels))


def test_w_gen_zero_keeps_a_single_model():
    X = np.random.default_rng(2).normal(scale=100.0, size=(50, 3))
    labels, part = Partition.empty(3).assign(X, np.ones(3), 0.0)
    assert part.num_models == 1
    np.testing.assert_array_equal(labels, 0)
    np.testing.assert_allclose(part.centers[0], X.mean(axis=0), rtol=1e-12)


def test_w_gen_one_opens_a_model_per_distinct_pair():
    X = np.array([[0.0], [1e-3], [0.0], [2.0]])
    labels, part = Partition.empty(1).assign(X, W1, 1.0)
    np.testing.assert_array_equal(labels, [0, 1, 0, 2])  # an exact repeat is at w = 1 and joins
    assert part.num_models == 3


def test_cap_nearest_sends_pairs_to_the_nearest_model(caplog):
    with caplog.at_level(logging.WARNING):
        labels, part = Partition.empty(1).assign(
            [[0.0], [10.0], [20.0], [14.0], [-5.0]], W1, W_JOIN_WITHIN_ONE, max_models=2
        )
    np.testing.assert_array_equal(labels, [0, 1, 1, 1, 0])
    np.testing.assert_allclose(part.centers, [[-2.5], [44.0 / 3]])
    assert not caplog.records


def test_cap_drop_labels_minus_one_and_warns_with_the_count(caplog):
    part0 = Partition.empty(1)
    with caplog.at_level(logging.WARNING, logger="solar_gp.local.partition"):
        labels, part = part0.assign(
            [[0.0], [10.0], [20.0], [10.5], [30.0]], W1, W_JOIN_WITHIN_ONE, max_models=2, on_cap="drop"
        )
    np.testing.assert_array_equal(labels, [0, 1, -1, 1, -1])
    np.testing.assert_array_equal(part.counts, [1, 2])
    assert [r.levelname for r in caplog.records] == ["WARNING"]
    assert "dropped 2 of 5" in caplog.records[0].getMessage()


def test_cap_below_current_size_opens_no_model():
    part = Partition(np.array([[0.0], [5.0], [10.0]]), np.array([1, 1, 1]))
    labels, new = part.assign([[100.0]], W1, 0.5, max_models=2)
    np.testing.assert_array_equal(labels, [2])
    assert new.num_models == 3


def test_a_new_model_with_too_few_inputs_is_not_opened():
    part = Partition(np.array([[0.0]]), np.array([3]))
    X = [[0.5], [5.0], [5.5], [10.0], [20.0], [20.2], [20.4], [0.2]]
    labels, new = part.assign(X, W1, W_JOIN_WITHIN_ONE, min_new_inputs=3)
    np.testing.assert_array_equal(labels, [0, UNOPENED, UNOPENED, UNOPENED, 1, 1, 1, 0])
    np.testing.assert_allclose(new.centers, [[(0.0 * 3 + 0.5 + 0.2) / 5], [20.2]])
    np.testing.assert_array_equal(new.counts, [5, 3])
    opened_all, everything = part.assign(X, W1, W_JOIN_WITHIN_ONE)  # min_new_inputs=1: the paper's rule
    np.testing.assert_array_equal(opened_all, [0, 1, 1, 2, 3, 3, 3, 0])
    assert everything.num_models == 4


def test_an_existing_model_keeps_its_inputs_whatever_min_new_inputs():
    part = Partition(np.array([[0.0], [10.0]]), np.array([1, 1]))
    labels, new = part.assign([[10.5], [30.0]], W1, W_JOIN_WITHIN_ONE, min_new_inputs=5)
    np.testing.assert_array_equal(labels, [1, UNOPENED])
    np.testing.assert_array_equal(new.counts, [1, 2])


def test_dropped_and_unopened_inputs_are_told_apart():
    part = Partition(np.array([[0.0]]), np.array([1]))
    labels, new = part.assign(
        [[5.0], [10.0], [10.1]], W1, W_JOIN_WITHIN_ONE, max_models=2, on_cap="drop", min_new_inputs=2
    )
    np.testing.assert_array_equal(labels, [UNOPENED, DROPPED, DROPPED])
    assert new.num_models == 1


def test_assign_never_mutates_the_partition():
    part = Partition(np.array([[0.0, 0.0]]), np.array([3]))
    centers, counts = part.centers.copy(), part.counts.copy()
    _, new = part.assign([[0.1, 0.0], [9.0, 9.0]], np.ones(2), 0.5)
    np.testing.assert_array_equal(part.centers, centers)
    np.testing.assert_array_equal(part.counts, counts)
    assert new is not part and new.num_models == 2


def test_partition_is_immutable():
    source = np.array([[1.0, 2.0]])
    part = Partition(source, np.array([1]))
    source[0, 0] = 99.0
    assert part.centers[0, 0] == 1.0
    with pytest.raises(ValueError):
        part.centers[0, 0] = 5.0
    with pytest.raises(ValueError):
        part.counts[0] = 5
    with pytest.raises(dataclasses.FrozenInstanceError):
        part.centers = np.zeros((1, 2))


def test_empty_partition():
    part = Partition.empty(4)
    assert part.num_models == 0 and part.input_dim == 4
    labels, part = part.assign(np.zeros((0, 4)), np.ones(4), 0.5)
    assert labels.shape == (0,) and part.num_models == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"X": np.zeros(2)}, "X must be a 2-D"),
        ({"X": np.zeros((1, 3))}, "X must have 2 columns"),
        ({"X": [[np.nan, 0.0]]}, "X contains NaN"),
        ({"W": np.ones(3)}, "W must be the diagonal"),
        ({"W": np.array([1.0, 0.0])}, "W must be finite and positive"),
        ({"W": np.array([1.0, -1.0])}, "W must be finite and positive"),
        ({"w_gen": -0.1}, "w_gen must be in"),
        ({"w_gen": 1.5}, "w_gen must be in"),
        ({"w_gen": np.nan}, "w_gen must be in"),
        ({"max_models": 0}, "max_models must be"),
        ({"max_models": 2.5}, "max_models must be"),
        ({"on_cap": "oldest"}, "on_cap must be one of"),
        ({"min_new_inputs": 0}, "min_new_inputs must be an integer >= 1"),
        ({"min_new_inputs": 1.5}, "min_new_inputs must be an integer >= 1"),
        ({"min_new_inputs": 2.0}, "min_new_inputs must be an integer >= 1"),
        ({"min_new_inputs": True}, "min_new_inputs must be an integer >= 1"),
    ],
)
def test_assign_rejects_bad_arguments(kwargs, match):
    args = {"X": np.zeros((1, 2)), "W": np.ones(2), "w_gen": 0.5} | kwargs
    options = {key: args.pop(key) for key in ("max_models", "on_cap", "min_new_inputs") if key in args}
    with pytest.raises(ValueError, match=match):
        Partition.empty(2).assign(args["X"], args["W"], args["w_gen"], **options)


@pytest.mark.parametrize(
    ("centers", "counts", "match"),
    [
        (np.zeros(2), np.ones(1), "centers must be"),
        (np.zeros((2, 2)), np.ones(3), "counts must have shape"),
        (np.zeros((1, 2)), np.zeros(1), "counts must be positive"),
        (np.full((1, 2), np.inf), np.ones(1), "centers must be finite"),
    ],
)
def test_partition_rejects_bad_state(centers, counts, match):
    with pytest.raises(ValueError, match=match):
        Partition(centers, counts)


def test_proximity_rejects_mismatched_centers():
    with pytest.raises(ValueError, match="centers must have 2 columns"):
        proximity(np.zeros((1, 2)), np.zeros((1, 3)), np.ones(2))
