"""solar_gp.gp.lazy: LazyOSGPR equals the OSGPR it stands for, and SolarGP's lazy run equals the built one."""

import copy
import pickle

import GPy
import numpy as np
import pytest
from conftest import sine_data

from solar_gp import OSGPR, SolarGP
from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.gp.lean import lean_path
from solar_gp.gp.training import bound_inducing_inputs, train

TOLERANCE = 1e-8


@pytest.fixture
def built_path(monkeypatch):
    """Every LazyOSGPR successor built as a GPy OSGPR at once: the path SolarGP took before it was lazy."""
    original = LazyOSGPR.successor

    def built_successor(self, *args, **kwargs):
        return LazyOSGPR(original(self, *args, **kwargs).model)

    def switch(enabled: bool):
        if enabled:
            monkeypatch.setattr(LazyOSGPR, "successor", built_successor)
        else:
            monkeypatch.setattr(LazyOSGPR, "successor", original)

    return switch


def constraints_of(model) -> dict:
    """Each transform of a GPy model (by its description) and the parameter indices it covers."""
    return {str(transform): indices.tolist() for transform, indices in model.constraints.items()}


def arm_batches(num_batches, *, d=2, r=3, n=12, seed=0):
    """A drifting stream: batch i has inputs around a centre that moves by half a unit per batch."""
    batches = []
    for i in range(num_batches):
        X, Y = sine_data(n, d=d, r=r, seed=seed + i, low=-1.0 + 0.5 * i, high=0.0 + 0.5 * i)
        batches.append((X, Y))
    return batches


def run(settings, batches):
    solar = SolarGP(**settings)
    solar.initialize(*batches[0])
    for X, Y in batches[1:]:
        solar.update(X, Y)
    return solar


def assert_same_models(lazy: SolarGP, built: SolarGP, queries):
    assert lazy.num_models == built.num_models
    np.testing.assert_allclose(lazy.W, built.W, rtol=TOLERANCE)
    for a, b in zip((lazy.base_model, *lazy.local_models), (built.base_model, *built.local_models)):
        assert isinstance(a, OSGPR) and a.name == b.name
        np.testing.assert_allclose(a.param_array, b.param_array, rtol=TOLERANCE, atol=TOLERANCE)
        assert constraints_of(a) == constraints_of(b)
    for got, expected in zip(lazy.predict(queries), built.predict(queries)):
        np.testing.assert_allclose(got, expected, rtol=TOLERANCE, atol=TOLERANCE)


SETTINGS = {
    "restricted": dict(num_inducing=6, w_gen=0.8, max_iters=8, seed=0),
    "posterior_region": dict(
        num_inducing=6, w_gen=0.8, max_iters=8, new_model_seeding="posterior", inducing_region=True, seed=1
    ),
    "hyperparameters_refresh": dict(
        num_inducing=5,
        w_gen=0.7,
        max_iters=8,
        new_model_seeding="hyperparameters",
        inducing_refresh=0.4,
        base_inducing=8,
        seed=2,
    ),
}


@pytest.mark.parametrize("name", sorted(SETTINGS))
def test_solar_run_equals_the_path_that_builds_every_model(name, built_path):
    batches = arm_batches(6)
    queries = np.vstack([X for X, _ in batches])
    lazy = run(SETTINGS[name], batches)
    built_path(True)
    built = run(SETTINGS[name], batches)
    assert lazy.num_models > 1
    snapshot_queries = queries[::5]
    for got, expected in zip(
        lazy.snapshot().predict(snapshot_queries), built.snapshot().predict(snapshot_queries)
    ):
        np.testing.assert_allclose(got, expected, rtol=TOLERANCE, atol=TOLERANCE)
    assert_same_models(lazy, built, queries)


def test_updated_models_are_built_only_when_asked_for_and_building_changes_nothing():
    batches = arm_batches(4)
    solar = run(SETTINGS["restricted"], batches)
    state = solar._state
    assert not state.base.is_built and not any(m.is_built for m in state.local[: solar.num_models - 1])
    queries = batches[-1][0]
    before = solar.predict(queries), solar.snapshot().predict(queries), solar.W.copy()
    models = solar.local_models  # builds them
    assert all(isinstance(m, OSGPR) for m in models) and all(m.is_built for m in solar._state.local)
    assert solar.local_models[0] is models[0]  # built once
    after = solar.predict(queries), solar.snapshot().predict(queries), solar.W.copy()
    for x, y in zip(
        np.concatenate([np.concatenate(before[0]), np.concatenate(before[1])]).ravel(),
        np.concatenate([np.concatenate(after[0]), np.concatenate(after[1])]).ravel(),
    ):
        assert x == y
    np.testing.assert_array_equal(before[2], after[2])


def test_a_built_model_is_what_a_gpy_user_expects():
    solar = run(SETTINGS["posterior_region"], arm_batches(4))
    model = solar.local_models[-1]
    assert "osgpr" not in str(model) and model.name in str(model)
    np.random.seed(0)
    assert model.checkgrad(tolerance=1e-3)
    bound = model.log_likelihood()
    model.optimize(max_iters=5)
    assert model.log_likelihood() >= bound - 1e-9
    mean, var = model.predict(np.zeros((2, 2)))
    assert mean.shape == (2, 3) and var.shape == (2, 1)


def test_a_change_to_a_built_model_is_what_the_next_update_starts_from(built_path):
    batches = arm_batches(5)
    results = []
    for built in (False, True):
        built_path(built)
        solar = run(SETTINGS["restricted"], batches[:4])
        solar.base_model.kern.variance = 0.5  # a user's change, through the GPy model
        solar.update(*batches[4])
        results.append(solar)
    assert_same_models(*results, np.vstack([X for X, _ in batches]))


@pytest.mark.parametrize("bounded", [False, True], ids=["free", "bounded_Z"])
@pytest.mark.parametrize("fixed_variance", [False, True], ids=["free_variance", "fixed_variance"])
def test_update_and_train_equal_osgpr_update_and_train(bounded, fixed_variance):
    X, Y = sine_data(30, d=2, r=2, seed=0)
    kernel = GPy.kern.RBF(2, ARD=True)
    if fixed_variance:
        kernel.variance.fix(1.3)
    first = OSGPR(X, Y, kernel, X[:7] + 0.01, likelihood=GPy.likelihoods.Gaussian(variance=0.05))
    train(first, 10)
    X2, Y2 = sine_data(15, d=2, r=2, seed=1, low=-1.0, high=4.0)
    Z2 = np.vstack([first.Z.values[:5], X2[:3]])
    expected = first.update(X2, Y2, Z=Z2)
    lazy = LazyOSGPR(first).update(X2, Y2, Z=Z2)
    assert not lazy.is_built
    assert lazy.num_hyperparameters == LazyOSGPR(expected).num_hyperparameters == 4
    if bounded:
        low, high = np.array([-1.0, -2.0]), np.array([2.5, 2.0])
        bound_inducing_inputs(expected, low, high)
        lazy.bound_inducing_inputs(low, high)
    train(expected, 10)
    lazy.train(10)
    queries = np.random.default_rng(3).uniform(-3, 4, (9, 2))
    for got, want in zip(lazy.predict(queries), expected.predict(queries)):
        np.testing.assert_allclose(got, want, rtol=TOLERANCE, atol=TOLERANCE)
    prior, expected_prior = lazy.streaming_prior(), expected.streaming_prior()
    for name in ("Z", "Kaa", "Delta", "eta"):
        np.testing.assert_allclose(
            getattr(prior, name), getattr(expected_prior, name), rtol=TOLERANCE, atol=TOLERANCE
        )
    model = lazy.model
    np.testing.assert_allclose(model.param_array, expected.param_array, rtol=TOLERANCE, atol=TOLERANCE)
    assert constraints_of(model) == constraints_of(expected)
    assert model.log_likelihood() == pytest.approx(expected.log_likelihood(), rel=1e-10)


def test_a_noise_variance_below_the_floor_is_floored_as_train_floors_it():
    X, Y = sine_data(20, d=2, r=1, seed=4)
    first = OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), X[:6], likelihood=GPy.likelihoods.Gaussian(variance=1e-12))
    X2, Y2 = sine_data(10, d=2, r=1, seed=5)
    expected = first.update(X2, Y2)
    lazy = LazyOSGPR(first).update(X2, Y2)
    train(expected, 5)
    lazy.train(5)
    np.testing.assert_allclose(lazy.model.param_array, expected.param_array, rtol=TOLERANCE)
    assert constraints_of(lazy.model) == constraints_of(expected)


@pytest.mark.parametrize(
    "make_kernel",
    [lambda: GPy.kern.Matern52(2, ARD=True), lambda: GPy.kern.RBF(2) + GPy.kern.White(2, variance=1e-3)],
    ids=["matern52", "sum"],
)
def test_other_kernels_are_built_at_once_and_trained_by_gpy(make_kernel):
    X, Y = sine_data(20, d=2, r=2, seed=0)
    first = LazyOSGPR(OSGPR(X, Y, make_kernel(), X[:6], likelihood=GPy.likelihoods.Gaussian(variance=0.1)))
    second = first.update(*sine_data(10, d=2, r=2, seed=1))
    assert second.is_built and second.rbf is None
    second.train(3)
    assert second.model.optimization_runs  # GPy's optimize ran
    solar = SolarGP(num_inducing=5, w_gen=0.8, kernel=make_kernel(), max_iters=3, seed=0)
    solar.initialize(*sine_data(15, d=2, r=2, seed=2))
    solar.update(*sine_data(8, d=2, r=2, seed=3, low=2.0, high=4.0))
    assert solar._state.base.is_built and all(m.is_built for m in solar._state.local)


@pytest.mark.parametrize(
    "make_kernel, prior_variance",
    [
        (lambda: GPy.kern.RBF(2, ARD=True), 1.0),
        (lambda: GPy.kern.Matern52(2, variance=2.5) + GPy.kern.White(2, variance=0.5), 3.0),
    ],
    ids=["rbf", "sum"],
)
def test_the_signal_variance_is_the_prior_variance_of_f_at_the_inducing_inputs(make_kernel, prior_variance):
    X, Y = sine_data(20, d=2, r=2, seed=0)
    model = LazyOSGPR(OSGPR(X, Y, make_kernel(), X[:6], likelihood=GPy.likelihoods.Gaussian(variance=0.1)))
    following = model.update(*sine_data(10, d=2, r=2, seed=1))
    for lazy in (model, following):
        assert lazy.signal_variance == pytest.approx(prior_variance, rel=1e-12)
        assert lazy.signal_variance == pytest.approx(
            np.mean(lazy.model.kern.Kdiag(lazy.model.Z.values)), rel=1e-12
        )


def test_without_the_lean_path_every_model_is_built():
    X, Y = sine_data(20, d=2, r=2, seed=0)
    first = LazyOSGPR(OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), X[:6]))
    deferred = first.update(*sine_data(10, d=2, r=2, seed=1))
    with lean_path(False):
        assert first.update(*sine_data(10, d=2, r=2, seed=1)).is_built
        assert deferred.update(*sine_data(10, d=2, r=2, seed=2)).is_built
        assert not deferred.is_built  # a successor is built from the arrays, as OSGPR.update builds it


def test_copies_and_pickles_predict_as_the_original():
    solar = run(SETTINGS["restricted"], arm_batches(4))
    queries = arm_batches(5)[-1][0]
    expected = solar.predict(queries)
    for twin in (copy.deepcopy(solar), pickle.loads(pickle.dumps(solar))):
        for got, want in zip(twin.predict(queries), expected):
            np.testing.assert_array_equal(got, want)
        twin.update(*arm_batches(5)[-1])
    assert not solar._state.base.is_built


def test_bad_batches_are_rejected_as_osgpr_rejects_them():
    X, Y = sine_data(20, d=2, r=2, seed=0)
    first = LazyOSGPR(OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), X[:6]))
    with pytest.raises(ValueError, match="Y must have 2 column|output column"):
        first.update(X[:3], Y[:3, :1])
    with pytest.raises(ValueError, match="X contains"):
        first.update(np.full((2, 2), np.nan), Y[:2])
    with pytest.raises(ValueError, match="Xnew must have 2 column"):
        first.update(X[:3], Y[:3]).predict(np.zeros((1, 3)))


@pytest.mark.parametrize("fixed_variance", [False, True], ids=["free_variance", "fixed_variance"])
def test_a_held_training_equals_the_gpy_model_trained_with_its_hyperparameters_fixed(fixed_variance):
    X, Y = sine_data(25, d=2, r=2, seed=6)
    kernel = GPy.kern.RBF(2, ARD=True, lengthscale=[0.9, 1.2])
    if fixed_variance:
        kernel.variance.fix(1.3)
    first = OSGPR(X, Y, kernel, X[:6] + 0.01, likelihood=GPy.likelihoods.Gaussian(variance=1e-12))
    X2, Y2 = sine_data(12, d=2, r=2, seed=7, low=-1.0, high=4.0)
    deferred = LazyOSGPR(first).update(X2, Y2)
    built = LazyOSGPR(first.update(X2, Y2))
    assert not deferred.is_built and built.is_built
    for model in (deferred, built):
        model.train(8, hold=True)
    got, expected = deferred.model, built.model
    hyperparameters = slice(first.Z.size, None)
    np.testing.assert_array_equal(expected.param_array[hyperparameters], first.param_array[hyperparameters])
    assert expected.likelihood.variance.item() == 1e-12  # held, so not floored
    assert not np.array_equal(expected.Z.values, first.Z.values)
    np.testing.assert_allclose(got.param_array, expected.param_array, rtol=TOLERANCE, atol=TOLERANCE)
    assert constraints_of(got) == constraints_of(expected) == constraints_of(first.update(X2, Y2))
    for model in (deferred, built):  # freed again: the next training learns them
        model.train(3)
    np.testing.assert_allclose(deferred.model.param_array, built.model.param_array, rtol=TOLERANCE)
