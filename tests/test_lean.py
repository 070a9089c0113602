"""solar_gp.gp.lean: the lean path's bound and gradients equal GPy's path, its optimum, its fallback."""

import warnings

import GPy
import numpy as np
import pytest
from conftest import sine_data

from solar_gp import OSGPR
from solar_gp.gp import linalg
from solar_gp.gp.lean import LeanLBFGSB, LeanObjective, lean_path, lean_path_enabled, lean_path_unsupported
from solar_gp.gp.training import floor_noise, train

RBF_KERNELS = {
    "ard": lambda d: GPy.kern.RBF(d, ARD=True, lengthscale=np.linspace(0.8, 1.4, d), variance=1.3),
    "isotropic": lambda d: GPy.kern.RBF(d, lengthscale=1.1, variance=0.9),
}


def model_pair(make_kernel, R, N, streaming, seed=0):
    """An OSGPR (first batch, or the second of a chain) with the package's noise floor, on GPy's path."""
    with lean_path(False):
        X, Y = sine_data(30, d=2, r=R, seed=seed)
        Z = X[np.random.default_rng(seed).choice(30, 6, replace=False)] + 0.05
        model = OSGPR(X, Y, make_kernel(2), Z, likelihood=GPy.likelihoods.Gaussian(variance=0.05))
        floor_noise(model.likelihood)
        if streaming:
            model = model.update(*sine_data(N, d=2, r=R, seed=seed + 1, low=-1.0, high=4.0))
        elif N != 30:
            model = OSGPR(
                *sine_data(N, d=2, r=R, seed=seed + 2),
                model.kern.copy(),
                Z,
                likelihood=model.likelihood.copy(),
            )
    return model


def gpy_objective(model, x):
    """GPy's own objective and gradient at x, with GPy's kernels (today's path)."""
    with lean_path(False):
        value, gradient = model._objective_grads(x)
        return value, gradient.copy()


@pytest.mark.parametrize("kernel", sorted(RBF_KERNELS))
@pytest.mark.parametrize("R", [1, 3])
@pytest.mark.parametrize("streaming", [False, True], ids=["first_batch", "streaming"])
@pytest.mark.parametrize("N", [5, 40])  # a batch stacked into GPy's one kernel call, or not
def test_bound_and_gradient_equal_gpy_path(kernel, R, streaming, N):
    model = model_pair(RBF_KERNELS[kernel], R, N, streaming)
    objective = LeanObjective.of_model(model)
    x0 = model.optimizer_array.copy()
    for x in (x0, x0 + np.random.default_rng(1).normal(scale=0.1, size=x0.size)):
        value, gradient = objective(x)
        expected_value, expected_gradient = gpy_objective(model, x)
        assert value == pytest.approx(expected_value, rel=1e-10, abs=1e-10)
        np.testing.assert_allclose(
            gradient, expected_gradient, rtol=1e-10, atol=1e-10 * np.abs(expected_gradient).max()
        )


def test_fixed_parameters_and_the_noise_floor_are_respected():
    """Fixed parameters drop out of x; the noise floor's Logistic and Logexp map x as GPy's optimiser does."""
    model = model_pair(RBF_KERNELS["ard"], 2, 10, streaming=True)
    model.kern.variance.fix()
    model.likelihood.variance = 2e-8  # near the floor, where the Logistic transform bends
    objective = LeanObjective.of_model(model)
    x = model.optimizer_array.copy()
    assert x.size == model.size - 1
    np.testing.assert_array_equal(objective.parameters(x), model.param_array)
    value, gradient = objective(x)
    expected_value, expected_gradient = gpy_objective(model, x)
    assert value == pytest.approx(expected_value, rel=1e-10)
    np.testing.assert_allclose(
        gradient, expected_gradient, rtol=1e-10, atol=1e-10 * np.abs(expected_gradient).max()
    )


@pytest.mark.parametrize("kernel", sorted(RBF_KERNELS))
@pytest.mark.parametrize("streaming", [False, True], ids=["first_batch", "streaming"])
def test_model_evaluated_in_numpy_equals_gpy_kernels(kernel, streaming):
    """An OSGPR with a plain RBF kernel evaluates it in numpy: the same bound, gradients and posterior."""
    model = model_pair(RBF_KERNELS[kernel], 3, 8, streaming)
    with lean_path(False):
        model.parameters_changed()
        reference = (model.log_likelihood(), model.gradient.copy(), model.posterior, model.streaming_prior())
    model.parameters_changed()
    assert model.log_likelihood() == pytest.approx(reference[0], rel=1e-12)
    np.testing.assert_allclose(
        model.gradient, reference[1], rtol=1e-10, atol=1e-10 * np.abs(reference[1]).max()
    )
    np.testing.assert_allclose(
        model.posterior.woodbury_vector, reference[2].woodbury_vector, rtol=1e-10, atol=1e-12
    )
    np.testing.assert_allclose(
        model.posterior.woodbury_inv, reference[2].woodbury_inv, rtol=1e-10, atol=1e-12
    )
    np.testing.assert_allclose(model.streaming_prior().Delta, reference[3].Delta, rtol=1e-10, atol=1e-12)


def test_optimum_is_gpy_optimize_optimum():
    """On a well-conditioned problem both paths reach the same optimum (close, not bitwise)."""
    X, Y = sine_data(60, d=2, r=2, seed=3, noise=0.1)
    models = [
        OSGPR(
            X, Y, GPy.kern.RBF(2, ARD=True), X[:8].copy(), likelihood=GPy.likelihoods.Gaussian(variance=0.5)
        )
        for _ in range(2)
    ]
    models[0].optimize(max_iters=1000)
    with lean_path(False):
        models[1].optimize(max_iters=1000)
    lean, gpy = models
    assert "lean path" in lean.optimization_runs[-1].opt_name
    assert "lean path" not in gpy.optimization_runs[-1].opt_name
    assert lean.log_likelihood() == pytest.approx(gpy.log_likelihood(), rel=1e-6)
    Xs = sine_data(20, d=2, seed=4)[0]
    for a, b in zip(lean.predict(Xs), gpy.predict(Xs)):
        np.testing.assert_allclose(a, b, rtol=1e-3, atol=1e-4)


def test_optimize_installs_the_evaluation_at_its_optimum_and_records_the_run():
    model = model_pair(RBF_KERNELS["ard"], 2, 20, streaming=True)
    before = model.log_likelihood()
    run = model.optimize(max_iters=15)
    assert model.optimization_runs[-1] is run and 0 < run.funct_eval <= 16  # scipy may end a line search
    assert model.log_likelihood() > before
    assert run.f_opt == pytest.approx(-model.log_likelihood(), rel=1e-12)
    installed = (model.log_likelihood(), model.gradient.copy(), model.posterior.woodbury_vector.copy())
    with lean_path(False):
        model.parameters_changed()  # evaluated afresh, with GPy's kernels
    assert installed[0] == pytest.approx(model.log_likelihood(), rel=1e-10)
    np.testing.assert_allclose(
        installed[1], model.gradient, rtol=1e-8, atol=1e-8 * np.abs(model.gradient).max()
    )
    np.testing.assert_allclose(installed[2], model.posterior.woodbury_vector, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(
    "make_kernel",
    [lambda d: GPy.kern.Matern52(d, lengthscale=1.1), lambda d: GPy.kern.RBF(d) + GPy.kern.Linear(d)],
    ids=["matern52", "rbf_plus_linear"],
)
def test_other_kernels_fall_back_to_gpy_path(make_kernel):
    X, Y = sine_data(30, d=2, r=2, seed=5)
    models = [OSGPR(X, Y, make_kernel(2), X[:6].copy()) for _ in range(2)]
    assert "not a plain GPy.kern.RBF" in lean_path_unsupported(models[0])
    with pytest.raises(ValueError, match="lean path cannot optimise"):
        LeanObjective.of_model(models[0])
    train(models[0], 20)
    floor_noise(models[1].likelihood)
    models[1].optimize(optimizer="lbfgsb", max_iters=20)
    assert "lean path" not in models[0].optimization_runs[-1].opt_name
    np.testing.assert_array_equal(models[0].param_array, models[1].param_array)


def test_unsupported_models_and_the_switch():
    X, Y = sine_data(20, d=2, seed=6)
    assert "not an OSGPR" in lean_path_unsupported(GPy.models.SparseGPRegression(X, Y, num_inducing=4))
    model = OSGPR(X, Y, GPy.kern.RBF(2), X[:4].copy())
    assert lean_path_unsupported(model) is None
    model.kern.variance.set_prior(GPy.priors.Gamma(2.0, 1.0))
    assert "priors" in lean_path_unsupported(model)
    assert lean_path_enabled()
    with lean_path(False):
        assert not lean_path_enabled()
        assert "switched off" in lean_path_unsupported(OSGPR(X, Y, GPy.kern.RBF(2), X[:4].copy()))
    assert lean_path_enabled()


def test_failed_evaluations_are_infinite_then_raise_as_in_gpy():
    """A trial point whose Kbb is not positive definite gives GPy's answer: inf and the last gradient."""
    X, Y = sine_data(20, d=1, seed=7)
    with linalg.jitter(0.0):
        model = OSGPR(X, Y, GPy.kern.RBF(1), X[:4].copy())
        objective = LeanObjective.of_model(model)
        x = model.optimizer_array.copy()
        good_value, good_gradient = objective(x)
        assert np.isfinite(good_value)
        bad = x.copy()
        bad[:2] = x[0]  # two equal inducing inputs: K(Z, Z) singular at zero jitter
        value, gradient = objective(bad)
        assert value == np.inf and np.all(np.isfinite(gradient)) and gradient.shape == x.shape
        for _ in range(model._allowed_failures - 1):
            objective(bad)
        with pytest.raises(np.linalg.LinAlgError):
            objective(bad)


def test_a_trial_point_far_out_prints_no_floating_point_warning():
    X, Y = sine_data(20, d=1, seed=7)
    model = OSGPR(X, Y, GPy.kern.RBF(1), X[:4].copy())
    objective = LeanObjective.of_model(model)
    far = model.optimizer_array.copy()
    far[model.Z.size + 1] = -740.0  # the lengthscale in the optimiser's space: about 1e-322
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value, gradient = objective(far)
    assert not np.isfinite(value) and gradient.shape == far.shape  # left to L-BFGS-B, as GPy leaves it


def test_lean_optimiser_is_a_gpy_optimiser():
    model = model_pair(RBF_KERNELS["isotropic"], 1, 10, streaming=False)
    run = model.optimize(optimizer=LeanLBFGSB(max_iters=5, gtol=1e-3))
    assert run.funct_eval <= 6 and run.status in ("Converged", "Maximum number of f evaluations reached")
    assert "lean path" in str(run)
