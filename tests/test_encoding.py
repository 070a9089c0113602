"""Tests for the sin/cos joint-angle encoding."""

import numpy as np
import pytest

from solar_gp.encoding import AngleEncoder


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def test_encode_column_order_is_all_sines_then_all_cosines():
    q = np.array([[0.1, -0.7, 2.5]])
    expected = np.array([[np.sin(0.1), np.sin(-0.7), np.sin(2.5), np.cos(0.1), np.cos(-0.7), np.cos(2.5)]])
    np.testing.assert_allclose(AngleEncoder(3).encode(q), expected)


@pytest.mark.parametrize("num_joints", [1, 4, 7])
def test_decode_inverts_encode_on_principal_angles(rng, num_joints):
    encoder = AngleEncoder(num_joints)
    q = rng.uniform(-np.pi, np.pi, size=(50, num_joints))
    assert encoder.encode(q).shape == (50, encoder.output_dim)
    np.testing.assert_allclose(encoder.decode(encoder.encode(q)), q, atol=1e-12)


def test_decode_wraps_angles_to_principal_range(rng):
    encoder = AngleEncoder(2)
    q = rng.uniform(-np.pi, np.pi, size=(20, 2))
    turns = rng.integers(-3, 4, size=q.shape)
    np.testing.assert_allclose(encoder.decode(encoder.encode(q + 2 * np.pi * turns)), q, atol=1e-9)


def test_decode_ignores_the_magnitude_of_unnormalised_pairs(rng):
    encoder = AngleEncoder(3)
    q = rng.uniform(-np.pi, np.pi, size=(30, 3))
    scale = np.tile(rng.uniform(0.05, 3.0, size=(30, 3)), 2)  # one positive factor per (sin, cos) pair
    np.testing.assert_allclose(encoder.decode(scale * encoder.encode(q)), q, atol=1e-12)


def test_output_dim_is_two_per_joint():
    assert AngleEncoder(5).output_dim == 10


@pytest.mark.parametrize("num_joints", [0, -2, 2.0, True])
def test_rejects_bad_num_joints(num_joints):
    with pytest.raises(ValueError, match="num_joints"):
        AngleEncoder(num_joints)


@pytest.mark.parametrize(
    ("method", "array", "message"),
    [
        ("encode", np.zeros((4, 3)), r"q must have shape \(N, 2\)"),
        ("encode", np.zeros(2), r"q must have shape \(N, 2\)"),
        ("encode", np.array([[0.0, np.nan]]), "q contains NaN"),
        ("decode", np.zeros((4, 3)), r"y must have shape \(N, 4\)"),
        ("decode", np.array([[0.0, 1.0, np.inf, 0.0]]), "y contains NaN or infinite"),
    ],
)
def test_rejects_bad_arrays(method, array, message):
    with pytest.raises(ValueError, match=message):
        getattr(AngleEncoder(2), method)(array)
