"""solar_gp.gp.linalg: the one jitter setting and the factorisation helpers."""

import numpy as np
import pytest

import solar_gp
from solar_gp.gp import linalg


def test_set_jitter_returns_previous_and_is_package_wide():
    original = solar_gp.get_jitter()
    try:
        assert solar_gp.set_jitter(1e-5) == original
        assert linalg.get_jitter() == 1e-5
        assert solar_gp.set_jitter(original) == 1e-5
    finally:
        solar_gp.set_jitter(original)


@pytest.mark.parametrize("bad", [-1e-6, np.nan, np.inf, "x"])
def test_set_jitter_rejects_bad_values(bad):
    original = solar_gp.get_jitter()
    with pytest.raises(ValueError):
        solar_gp.set_jitter(bad)
    assert solar_gp.get_jitter() == original


def test_jitter_context_restores():
    original = solar_gp.get_jitter()
    with linalg.jitter(1e-3):
        K = linalg.add_jitter(np.zeros((2, 2)))
    np.testing.assert_allclose(K, 1e-3 * np.eye(2))
    assert solar_gp.get_jitter() == original


def test_cholesky_solves_and_logdet():
    rng = np.random.default_rng(0)
    B = rng.standard_normal((5, 5))
    K = B @ B.T + 5 * np.eye(5)
    L = linalg.cholesky(K)
    rhs = rng.standard_normal((5, 3))
    np.testing.assert_allclose(L @ L.T, K, atol=1e-12)
    np.testing.assert_allclose(linalg.cho_solve(L, rhs), np.linalg.solve(K, rhs), atol=1e-12)
    np.testing.assert_allclose(linalg.inverse_lower(L), np.linalg.inv(L), atol=1e-12)
    np.testing.assert_allclose(linalg.solve_lower_transpose(L, rhs), np.linalg.solve(L.T, rhs), atol=1e-12)
    assert linalg.logdet_from_cholesky(L) == pytest.approx(np.linalg.slogdet(K)[1], abs=1e-12)


def test_cholesky_failure_names_the_matrix():
    with pytest.raises(linalg.NotPositiveDefiniteError, match="my matrix"):
        linalg.cholesky(np.array([[1.0, 2.0], [2.0, 1.0]]), "my matrix")


def test_factor_and_its_inverse_are_lower_triangular():
    rng = np.random.default_rng(1)
    B = rng.standard_normal((6, 6))
    L = linalg.cholesky(B @ B.T + 6 * np.eye(6))
    assert np.all(np.triu(L, 1) == 0.0)
    L_inv = linalg.inverse_lower(L)
    assert np.all(np.triu(L_inv, 1) == 0.0)
    np.testing.assert_allclose(L_inv @ L, np.eye(6), atol=1e-12)


def test_solves_accept_empty_blocks_and_non_contiguous_input():
    rng = np.random.default_rng(2)
    L = linalg.cholesky(np.diag([1.0, 4.0, 9.0]))
    assert linalg.solve_lower(L, np.zeros((3, 0))).shape == (3, 0)
    assert linalg.solve_lower(np.zeros((0, 0)), np.zeros((0, 2))).shape == (0, 2)
    assert linalg.inverse_lower(np.zeros((0, 0))).shape == (0, 0)
    rhs = rng.standard_normal((4, 3))[::-1].T[:, :2]  # a strided, transposed view: [3, 2]
    np.testing.assert_allclose(linalg.solve_lower(L, rhs), rhs / np.array([[1.0], [2.0], [3.0]]))


def test_singular_triangular_factor_raises():
    with pytest.raises(np.linalg.LinAlgError, match="diagonal entry 2"):
        linalg.solve_lower(np.array([[1.0, 0.0], [1.0, 0.0]]), np.ones((2, 1)))


def test_nested_single_threaded_blocks_limit_once_and_restore():
    import threadpoolctl

    from solar_gp.gp.linalg import single_threaded_blas

    def num_threads():
        return [info["num_threads"] for info in threadpoolctl.threadpool_info() if info["user_api"] == "blas"]

    before = num_threads()
    with single_threaded_blas():
        with single_threaded_blas():
            assert all(n == 1 for n in num_threads())
        assert all(n == 1 for n in num_threads())
    assert num_threads() == before
