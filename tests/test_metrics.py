"""Metrics: hand-computed values, the trivial predictor's MSLL of 0, and input errors."""

import numpy as np
import pytest

from solar_gp.metrics import msll, nmse, rmse, timing_summary, tracking_errors


def test_tracking_errors_are_row_norms():
    targets = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, -1.0]])
    reached = np.array([[3.0, 4.0], [1.0, 1.0], [2.0, 1.0]])
    np.testing.assert_allclose(tracking_errors(targets, reached), [5.0, 0.0, 2.0])


@pytest.mark.parametrize(
    "error, expected",
    [
        ([3.0, 4.0], np.sqrt(12.5)),  # per-step norms
        ([[1.0, -1.0], [3.0, -3.0]], np.sqrt(5.0)),  # residuals: over all entries
        ([0.0, 0.0, 0.0], 0.0),
    ],
)
def test_rmse_hand_computed(error, expected):
    assert rmse(error) == pytest.approx(expected)


def test_rmse_of_tracking_errors_is_the_step_norm_rmse():
    rng = np.random.default_rng(0)
    targets, reached = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    residuals = targets - reached
    assert rmse(tracking_errors(targets, reached)) == pytest.approx(np.sqrt(3.0) * rmse(residuals))


def test_nmse_hand_computed():
    y_true = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 4.0]])  # column variances 8/3 and 2
    y_pred = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 4.0]])  # column MSEs 2/3 and 1/3
    assert nmse(y_true, y_pred) == pytest.approx(0.5 * ((2 / 3) / (8 / 3) + (1 / 3) / 2))


@pytest.mark.parametrize("shape", [(30,), (30, 3)])
def test_nmse_of_the_test_mean_is_one_and_of_a_perfect_fit_zero(shape):
    y = np.random.default_rng(1).normal(size=shape)
    assert nmse(y, np.broadcast_to(y.mean(axis=0), shape)) == pytest.approx(1.0)
    assert nmse(y, y) == 0.0


def test_msll_hand_computed():
    y, mean, var = np.array([[1.0]]), np.array([[0.0]]), np.array([[1.0]])
    # model loss 1/2 log(2 pi) + 1/2; trivial N(0, 4) loss 1/2 log(8 pi) + 1/8
    expected = 0.5 + 0.5 * np.log(2 * np.pi) - 0.5 * np.log(8 * np.pi) - 1 / 8
    assert msll(y, mean, var, y_train_mean=0.0, y_train_var=4.0) == pytest.approx(expected)


@pytest.mark.parametrize("num_outputs", [1, 3])
def test_msll_of_the_trivial_predictor_is_zero(num_outputs):
    rng = np.random.default_rng(2)
    y_train, y_test = rng.normal(size=(50, num_outputs)), rng.normal(size=(20, num_outputs))
    mu, s2 = y_train.mean(axis=0), y_train.var(axis=0)
    mean, var = np.broadcast_to(mu, y_test.shape), np.broadcast_to(s2, y_test.shape)
    assert msll(y_test, mean, var, y_train_mean=mu, y_train_var=s2) == pytest.approx(0.0, abs=1e-12)


def test_msll_rewards_a_good_model_and_accepts_one_variance_per_point():
    rng = np.random.default_rng(3)
    y = rng.normal(size=(40, 2))
    score = msll(y, y + 0.01, np.full((40, 1), 1e-3), y_train_mean=0.0, y_train_var=1.0)
    assert score < -2.0


def test_timing_summary_hand_computed():
    summary = timing_summary([0.1, 0.2, 0.3, 0.4, 1.0])
    assert summary["count"] == 5
    assert summary["mean"] == pytest.approx(0.4)
    assert summary["median"] == pytest.approx(0.3)
    assert summary["p90"] == pytest.approx(0.76)  # linear interpolation between 0.4 and 1.0
    assert summary["max"] == pytest.approx(1.0)
    assert summary["total"] == pytest.approx(2.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: tracking_errors(np.zeros((3, 2)), np.zeros((3, 3))),
        lambda: tracking_errors(np.zeros(3), np.zeros(3)),
        lambda: rmse([]),
        lambda: rmse([1.0, np.nan]),
        lambda: rmse(np.zeros((2, 2, 2))),
        lambda: rmse(["a", "b"]),
        lambda: nmse(np.zeros((4, 1)), np.zeros((4, 1))),  # constant target column
        lambda: nmse(np.arange(4.0), np.arange(3.0)),
        lambda: msll(np.ones((2, 1)), np.ones((2, 1)), np.zeros((2, 1)), y_train_mean=0.0, y_train_var=1.0),
        lambda: msll(np.ones((2, 2)), np.ones((2, 2)), np.ones((2, 3)), y_train_mean=0.0, y_train_var=1.0),
        lambda: msll(
            np.ones((2, 2)), np.ones((2, 2)), np.ones((2, 2)), y_train_mean=[0.0] * 3, y_train_var=1.0
        ),
        lambda: msll(np.ones((2, 1)), np.ones((2, 1)), np.ones((2, 1)), y_train_mean=0.0, y_train_var=-1.0),
        lambda: msll(
            np.ones((2, 1)), np.full((2, 1), np.inf), np.ones((2, 1)), y_train_mean=0.0, y_train_var=1.0
        ),
        lambda: timing_summary([]),
        lambda: timing_summary([0.1, -0.2]),
        lambda: timing_summary([[0.1]]),
    ],
)
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()
