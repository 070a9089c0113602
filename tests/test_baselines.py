"""Baselines: each learns a growing sine stream behind SolarGP's interface, keeps its data policy,
rejects bad input without changing, and StreamingSparseGP is exactly one OSGPR chain."""

import GPy
import numpy as np
import pytest

from solar_gp.baselines import BatchSGPR, ExactGP, LocalGPR, NotInitializedError, StreamingSparseGP
from solar_gp.gp.osgpr import OSGPR
from solar_gp.gp.training import train
from solar_gp.metrics import rmse

BASELINES = {
    "streaming_sparse_gp": lambda **kw: StreamingSparseGP(20, max_iters=30, **kw),
    "batch_sgpr": lambda **kw: BatchSGPR(20, max_iters=30, **kw),
    "exact_gp": lambda **kw: ExactGP(max_points=150, max_iters=30, **kw),
    "local_gpr": lambda **kw: LocalGPR(0.5, max_points_per_model=60, max_iters=30, **kw),
}

# Held-out RMSE on [0, 4.5]^d after the stream below. Measured over stream seeds 0-5 (the test runs seed
# 0): 1-D max 0.017 for the three global models; 2-D max 0.066 (streaming), 0.066 (batch SGPR), 0.052
# (exact); local GPR max 0.078 (1-D) and 0.185 (2-D), its blend of local GPs that revert to the prior
# mean away from their data. Bounds are about twice those; predicting 0 scores about 0.7.
RMSE_BOUNDS = {
    ("streaming_sparse_gp", 1): 0.04,
    ("streaming_sparse_gp", 2): 0.12,
    ("batch_sgpr", 1): 0.04,
    ("batch_sgpr", 2): 0.12,
    ("exact_gp", 1): 0.04,
    ("exact_gp", 2): 0.10,
    ("local_gpr", 1): 0.15,
    ("local_gpr", 2): 0.30,
}


@pytest.fixture(autouse=True)
def seeded_global_rng():
    """GPy draws from numpy's global generator in places: seed it so every test is reproducible."""
    np.random.seed(0)


def target(X):
    """Two outputs (R = 2) of a smooth function of X: [N, d]."""
    return np.hstack([np.sin(X.sum(axis=1, keepdims=True)), np.cos(X[:, :1])])


def sine_stream(d, seed=0, *, num_updates=6):
    """A first batch of 30 pairs on [0, 1.5]^d, then batches of 15 on a domain growing to [0, 4.5]^d."""
    rng = np.random.default_rng(seed)
    batches = []
    for high, n in [(1.5, 30)] + [(1.5 + 0.5 * i, 15) for i in range(1, num_updates + 1)]:
        X = rng.uniform(0.0, high, (n, d))
        batches.append((X, target(X) + 0.01 * rng.standard_normal((n, 2))))
    return batches


def trained(name, d=1, num_updates=6, **options):
    """The baseline ``name`` (with ``options``) after the whole sine stream."""
    model = BASELINES[name](**options)
    first, *rest = sine_stream(d, num_updates=num_updates)
    model.initialize(*first)
    for batch in rest:
        model.update(*batch)
    return model


def held_out(d, n=200):
    """[n, d] test inputs spread over the final domain."""
    return np.random.default_rng(99).uniform(0.0, 4.5, (n, d))


@pytest.mark.parametrize("d", [1, 2])
@pytest.mark.parametrize("name", sorted(BASELINES))
def test_learns_a_growing_sine_stream(name, d):
    model = trained(name, d)
    X = held_out(d)
    mean, var = model.predict(X)
    assert mean.shape == var.shape == (X.shape[0], 2)
    assert np.all(var > 0.0)
    assert rmse(mean - target(X)) < RMSE_BOUNDS[name, d]
    assert (model.input_dim, model.output_dim, model.is_initialized) == (d, 2, True)
    fresh = BASELINES[name]()
    assert (fresh.input_dim, fresh.output_dim, fresh.is_initialized) == (None, None, False)


@pytest.mark.parametrize("name", ["streaming_sparse_gp", "batch_sgpr", "exact_gp"])
def test_single_model_baselines_have_one_model(name):
    assert trained(name, num_updates=1).num_models == 1


def test_batch_sgpr_trains_on_all_data_so_far():
    model = BatchSGPR(10, max_iters=5)
    batches = sine_stream(1, num_updates=3)
    model.initialize(*batches[0])
    assert model.num_data == 30
    for i, batch in enumerate(batches[1:], start=1):
        model.update(*batch)
        assert model.num_data == 30 + 15 * i
    np.testing.assert_array_equal(model.model.X, np.vstack([X for X, _ in batches]))
    assert model.model.Z.shape == (10, 1)


def test_exact_gp_keeps_the_most_recent_max_points():
    model = ExactGP(max_points=40, max_iters=5)
    batches = sine_stream(1, num_updates=4)
    model.initialize(*batches[0])
    assert model.num_data == 30
    for batch in batches[1:]:
        model.update(*batch)
        assert model.num_data <= 40
    np.testing.assert_array_equal(model.model.X, np.vstack([X for X, _ in batches])[-40:])


def test_exact_gp_warm_starts_from_the_previous_fit():
    model = ExactGP(max_iters=20)
    first, second = sine_stream(1, num_updates=1)
    model.initialize(*first)
    learned = model.model.param_array.copy()
    model.max_iters = 0
    model.update(*second)
    np.testing.assert_array_equal(model.model.param_array, learned)


def test_local_gpr_opens_models_as_the_domain_grows():
    """Batches on a window sliding from [0, 1.5] to [8, 9.5]: a model opens every few windows."""
    rng = np.random.default_rng(0)
    model = LocalGPR(0.8, max_iters=30)  # measured: 5 models (lengthscale 2.2 learned on [0, 1.5])
    windows = [rng.uniform(low, low + 1.5, (15, 1)) for low in range(9)]
    model.initialize(windows[0], target(windows[0]))
    counts = [model.num_models]
    for X in windows[1:]:
        model.update(X, target(X))
        counts.append(model.num_models)
    assert counts == sorted(counts)
    assert counts[0] == 1 and counts[-1] >= 4
    assert model.centers.shape == (model.num_models, 1)


def test_local_gpr_with_w_gen_zero_has_one_model():
    model = LocalGPR(0.0, max_iters=10)
    first, *rest = sine_stream(2, num_updates=3)
    model.initialize(*first)
    for batch in rest:
        model.update(*batch)
    assert model.num_models == 1
    np.testing.assert_allclose(model.centers[0], np.vstack([X for X, _ in [first, *rest]]).mean(axis=0))


def test_local_gpr_caps_each_model_and_drops_the_most_redundant_pair():
    kernel = GPy.kern.RBF(1, lengthscale=1.0)
    model = LocalGPR(0.0, max_points_per_model=3, kernel=kernel, max_iters=0)
    model.initialize(np.array([[0.0], [0.01], [1.0]]), np.zeros((3, 1)))
    model.update(np.array([[2.0]]), np.ones((1, 1)))
    held = np.sort(np.asarray(model.models[0].X).ravel())
    assert model.num_data == 3
    assert held[1:].tolist() == [1.0, 2.0] and held[0] in (0.0, 0.01)


def test_local_gpr_refresh_relearns_the_shared_hyperparameters():
    frozen = trained("local_gpr", num_updates=2)
    refreshed = trained("local_gpr", num_updates=2, refresh_every=1)
    first_fit = trained("local_gpr", num_updates=0)
    np.testing.assert_array_equal(frozen.kernel.param_array, first_fit.kernel.param_array)
    assert not np.allclose(refreshed.kernel.param_array, first_fit.kernel.param_array)


@pytest.mark.parametrize("num_nearest", [None, 1, 2])
def test_local_gpr_prediction_is_finite_far_from_every_center(num_nearest):
    model = trained("local_gpr", num_updates=4, num_nearest=num_nearest)
    assert model.num_models >= 2
    mean, var = model.predict(np.array([[-1e3], [1e3]]))
    assert np.all(np.isfinite(mean)) and np.all(var > 0.0)


def test_local_gpr_predicts_the_eq_11_weighted_mixture():
    model = trained("local_gpr", d=2, num_updates=4)
    X = held_out(2, n=15)
    lengthscale = model.kernel.lengthscale.values
    w = np.exp(-0.5 * np.sum(((X[:, None, :] - model.centers[None]) / lengthscale) ** 2, axis=2))  # [N, K]
    p = w / w.sum(axis=1, keepdims=True)
    local = [gp.predict(X) for gp in model.models]
    expected_mean = sum(p[:, [k]] * mean for k, (mean, _) in enumerate(local))
    expected_var = sum(p[:, [k]] * (var + (mean - expected_mean) ** 2) for k, (mean, var) in enumerate(local))
    mean, var = model.predict(X)
    assert model.num_models >= 2
    np.testing.assert_allclose(mean, expected_mean, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(var, expected_var, rtol=1e-10, atol=1e-12)


def test_local_gpr_nearest_model_alone_predicts_as_that_model():
    model = trained("local_gpr", num_updates=4, num_nearest=1)
    X = held_out(1, n=20)
    nearest = np.argmin(np.abs(X - model.centers.T), axis=1)
    mean, _ = model.predict(X)
    for i, k in enumerate(nearest):
        np.testing.assert_allclose(mean[i], model.models[k].predict(X[i : i + 1])[0][0])


def test_streaming_sparse_gp_is_one_osgpr_chain():
    """Without optimisation: the same Z, then each update is OSGPR.update on the new batch."""
    first, *rest = sine_stream(2, num_updates=2)
    model = StreamingSparseGP(12, max_iters=0)
    model.initialize(*first)
    noise = GPy.likelihoods.Gaussian(variance=model.noise_variance)
    chain = OSGPR(*first, GPy.kern.RBF(2, ARD=True), model.model.Z.values, likelihood=noise)
    for batch in rest:
        model.update(*batch)
        chain = chain.update(*batch)
        assert model.num_models == 1
    X = held_out(2, n=30)
    for ours, theirs in zip(model.predict(X), chain.predict(X)):
        np.testing.assert_allclose(ours, np.broadcast_to(theirs, ours.shape), rtol=1e-10, atol=1e-10)


def test_streaming_sparse_gp_optimises_each_link_as_osgpr_does():
    first, *rest = sine_stream(1, num_updates=2)
    start = StreamingSparseGP(10, max_iters=0, seed=3)
    start.initialize(*first)
    noise = GPy.likelihoods.Gaussian(variance=start.noise_variance)
    chain = OSGPR(*first, GPy.kern.RBF(1, ARD=True), start.model.Z.values, likelihood=noise)
    train(chain, 15)
    model = StreamingSparseGP(10, max_iters=15, seed=3)
    model.initialize(*first)
    for batch in rest:
        model.update(*batch)
        chain = chain.update(*batch)
        train(chain, 15)
    np.testing.assert_allclose(model.model.param_array, chain.param_array, rtol=1e-8)


def test_streaming_sparse_gp_tops_up_and_refreshes_its_inducing_inputs():
    first, second, third = sine_stream(1, num_updates=2)
    model = StreamingSparseGP(40, max_iters=0, inducing_refresh=0.25)
    model.initialize(*first)
    assert model.model.Z.shape == (30, 1)  # the whole first batch: it is smaller than 40
    model.update(*second)
    Z = model.model.Z.values
    assert Z.shape == (40, 1)
    assert np.isin(second[0], Z).sum() == 15  # 10 to top up, then 5 of 40 replaced by the 5 left
    old = model.model.Z.values.copy()
    model.update(*third)
    assert np.sum(~np.isin(model.model.Z.values, old)) == 10  # 25% of 40, all from the new batch
    assert np.all(np.isin(model.model.Z.values[~np.isin(model.model.Z.values, old)], third[0]))


BAD_UPDATES = {
    "X 1-D": lambda X, Y: (X[:, 0], Y),
    "Y 1-D": lambda X, Y: (X, Y[:, 0]),
    "X 3-D": lambda X, Y: (X[None], Y),
    "NaN in X": lambda X, Y: (np.where(np.arange(X.size).reshape(X.shape) == 3, np.nan, X), Y),
    "inf in Y": lambda X, Y: (X, np.where(np.arange(Y.size).reshape(Y.shape) == 0, np.inf, Y)),
    "wrong d": lambda X, Y: (np.hstack([X, X]), Y),
    "wrong R": lambda X, Y: (X, Y[:, :1]),
    "rows differ": lambda X, Y: (X[:-1], Y),
    "empty": lambda X, Y: (X[:0], Y[:0]),
    "not numeric": lambda X, Y: (np.full(X.shape, "a"), Y),
}


def fitted_model(name, **options):
    """A baseline trained briefly on the first 20 pairs of a 2-D stream."""
    X, Y = sine_stream(2, num_updates=0)[0]
    model = BASELINES[name](**options)
    model.max_iters = 5
    model.initialize(X[:20], Y[:20])
    return model


@pytest.fixture(params=sorted(BASELINES))
def fitted(request):
    """(name, a briefly trained baseline, a held-out X)."""
    return request.param, fitted_model(request.param), held_out(2, n=10)


@pytest.mark.parametrize("bad", sorted(BAD_UPDATES))
def test_bad_update_raises_and_changes_nothing(fitted, bad):
    _, model, X_test = fitted
    before = model.predict(X_test)
    X, Y = sine_stream(2, seed=1, num_updates=1)[1]
    num_models = model.num_models
    with pytest.raises(ValueError):
        model.update(*BAD_UPDATES[bad](X, Y))
    assert model.num_models == num_models
    for a, b in zip(before, model.predict(X_test)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("X", [np.zeros((3, 1)), np.zeros(2), np.full((2, 2), np.nan)])
def test_bad_predict_input_raises(fitted, X):
    with pytest.raises(ValueError, match="X"):
        fitted[1].predict(X)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_failed_training_restores_the_model(name, monkeypatch):
    """An update whose optimiser raises leaves the model as it was, random generator included."""
    # LocalGPR's updates train only when they refresh the hyperparameters.
    options = {"refresh_every": 1} if name == "local_gpr" else {}
    model, twin, X_test = fitted_model(name, **options), fitted_model(name, **options), held_out(2, n=10)
    before = model.predict(X_test)
    batch, next_batch = sine_stream(2, seed=2, num_updates=2)[1:]

    def failing_optimize(self, *args, **kwargs):
        raise np.linalg.LinAlgError("optimiser failed")

    with monkeypatch.context() as patch:
        patch.setattr(GPy.core.GP, "optimize", failing_optimize)
        with pytest.raises(np.linalg.LinAlgError):
            model.update(*batch)
    for a, b in zip(before, model.predict(X_test)):
        np.testing.assert_array_equal(a, b)
    model.update(*next_batch)
    twin.update(*next_batch)
    for a, b in zip(twin.predict(X_test), model.predict(X_test)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_update_and_predict_before_initialize_raise(name):
    model = BASELINES[name]()
    X, Y = sine_stream(1, num_updates=0)[0]
    with pytest.raises(NotInitializedError):
        model.update(X, Y)
    with pytest.raises(NotInitializedError):
        model.predict(X)
    assert issubclass(NotInitializedError, RuntimeError) and issubclass(NotInitializedError, ValueError)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_kernel_template_is_copied_and_checked(name):
    kernel = GPy.kern.RBF(1, ARD=True, lengthscale=0.7)
    model = BASELINES[name](kernel=kernel)
    model.max_iters = 5
    model.initialize(*sine_stream(1, num_updates=0)[0])
    np.testing.assert_array_equal(kernel.param_array, [1.0, 0.7])
    with pytest.raises(ValueError, match="kernel"):
        model.initialize(*sine_stream(2, num_updates=0)[0], reset=True)


@pytest.mark.parametrize(
    "make",
    [
        lambda: StreamingSparseGP(0),
        lambda: StreamingSparseGP(10, inducing_refresh=1.5),
        lambda: StreamingSparseGP(10, max_iters=-1),
        lambda: BatchSGPR(2.5),
        lambda: ExactGP(max_points=0),
        lambda: ExactGP(noise_variance=0.0),
        lambda: LocalGPR(1.2),
        lambda: LocalGPR(0.5, max_points_per_model=0),
        lambda: LocalGPR(0.5, num_nearest=0),
        lambda: LocalGPR(0.5, kernel=GPy.kern.Linear(1)),
    ],
)
def test_bad_options_raise_value_error(make):
    with pytest.raises(ValueError):
        make()


def test_kernel_must_be_a_gpy_kernel():
    with pytest.raises(TypeError, match="kernel"):
        ExactGP(kernel="rbf")


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_initialising_a_trained_model_again_needs_reset(name):
    model = BASELINES[name]()
    model.max_iters = 5
    first, second = sine_stream(1, num_updates=1)
    model.initialize(*first)
    X_test = np.linspace(-1.0, 1.0, 5)[:, None]
    before = model.predict(X_test)[0]
    with pytest.raises(ValueError, match="already initialised.*reset=True"):
        model.initialize(*second)
    np.testing.assert_array_equal(model.predict(X_test)[0], before)
    model.initialize(*second, reset=True)
    assert model.is_initialized and not np.array_equal(model.predict(X_test)[0], before)
