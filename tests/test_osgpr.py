"""OSGPR: gradients, exactness against closed forms and GPy, streaming = batch, and bad input."""

import pickle

import GPy
import numpy as np
import pytest
from conftest import sine_data

import solar_gp
from solar_gp import OSGPR, StreamingPrior
from solar_gp.gp.inference import KernelLayout


def first_model(make_kernel, X, Y, M=6, noise=0.05, seed=1):
    rng = np.random.default_rng(seed)
    Z = X[rng.choice(len(X), M, replace=False)] + 0.05
    return OSGPR(X, Y, make_kernel(X.shape[1]), Z, likelihood=GPy.likelihoods.Gaussian(variance=noise))


def chain(make_kernel, batches, M=6):
    """OSGPR models over consecutive batches, without optimisation."""
    models = [first_model(make_kernel, *batches[0], M=M)]
    for X, Y in batches[1:]:
        models.append(models[-1].update(X, Y))
    return models


def sgpr(X, Y, kern, Z, noise):
    """GPy's SparseGPRegression at the package jitter, the reference for the first batch."""
    m = GPy.models.SparseGPRegression(X, Y, kernel=kern, Z=Z)
    m.inference_method.const_jitter = solar_gp.get_jitter()
    m.likelihood.variance = noise
    return m


def central_difference_gradient(model, step=1e-5):
    """d(log bound)/d(optimizer parameters) by central differences."""
    x0 = model.optimizer_array.copy()
    grad = np.empty_like(x0)
    for i in range(x0.size):
        for sign in (1.0, -1.0):
            x = x0.copy()
            x[i] += sign * step
            model.optimizer_array = x
            value = model.log_likelihood()
            grad[i] = value if sign > 0 else (grad[i] - value) / (2 * step)
    model.optimizer_array = x0
    return grad


# ---------------------------------------------------------------- gradients


@pytest.mark.parametrize("R", [1, 3])
@pytest.mark.parametrize("N", [6, 40])  # batches stacked with Z in one kernel call (N <= M_b + M_a) or not
def test_checkgrad_first_second_and_third_batch(make_kernel, R, N):
    batches = [sine_data(N, d=2, r=R, seed=s, low=-3 + s, high=s) for s in range(3)]
    for i, model in enumerate(chain(make_kernel, batches)):
        np.random.seed(i)
        assert model.checkgrad(), f"batch {i + 1}, R={R}, N={N}"


@pytest.mark.parametrize("R", [1, 3])
@pytest.mark.parametrize("N", [5, 30])
def test_gradient_matches_central_differences(make_kernel, R, N):
    batches = [sine_data(N, d=2, r=R, seed=s, low=-2 + s, high=1 + s) for s in range(2)]
    for model in chain(make_kernel, batches, M=5):
        analytic = -model._transform_gradients(model.objective_function_gradients())
        numeric = central_difference_gradient(model)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-4, atol=1e-5)


def test_kernel_layouts_agree(make_kernel):
    """Stacking a small batch into the one kernel call changes no block and no gradient."""
    rng = np.random.default_rng(3)
    X, Y = sine_data(7, d=2, r=2, seed=4)
    model = chain(make_kernel, [sine_data(30, d=2, r=2, seed=5), (X, Y)])[1]
    stacked = KernelLayout.of(X, model.Z.values, model.prior)
    separate = KernelLayout(stacked.U[: stacked.num_inducing], *stacked[1:3], data_stacked=False)
    assert stacked.data_stacked and stacked.U.shape[0] == 6 + 6 + 7
    assert not KernelLayout.of(np.vstack([X, X]), model.Z.values, model.prior).data_stacked
    for a, b in zip(stacked.blocks(model.kern, X), separate.blocks(model.kern, X)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)
    grads = rng.normal(size=(12, 12)), rng.normal(size=(6, 7)), rng.normal(size=7)
    for a, b in zip(stacked.gradients(model.kern, X, *grads), separate.gradients(model.kern, X, *grads)):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)


def test_optimize_learns_hyperparameters_and_inducing_inputs(make_kernel):
    X, Y = sine_data(80, d=2, r=2, seed=3)
    model = first_model(make_kernel, X, Y, M=8, noise=1.0)
    before_bound, before_params, before_Z = model.log_likelihood(), model.param_array.copy(), model.Z.copy()
    model.optimize(max_iters=200)
    assert model.log_likelihood() > before_bound + 10.0
    assert np.max(np.abs(model.Z - before_Z)) > 1e-2
    assert np.max(np.abs(model.kern.param_array - before_params[-model.kern.size - 1 : -1])) > 1e-2
    assert model.likelihood.variance.item() < 0.5

    streamed = model.update(*sine_data(40, d=2, r=2, seed=4, low=1.0, high=5.0))
    before = streamed.log_likelihood()
    streamed.optimize(max_iters=200)
    assert streamed.log_likelihood() > before


# ---------------------------------------------------------------- exactness


@pytest.mark.parametrize("R", [1, 3])
def test_first_batch_equals_gpy_sparse_gp_regression(make_kernel, R):
    X, Y = sine_data(60, d=2, r=R, seed=5)
    model = first_model(make_kernel, X, Y, M=7)
    reference = sgpr(X, Y, model.kern.copy(), model.Z.values.copy(), 0.05)
    Xs = sine_data(25, d=2, seed=6)[0]
    assert model.log_likelihood() == pytest.approx(reference.log_likelihood().item(), rel=1e-10, abs=1e-8)
    for ours, theirs in zip(model.predict(Xs), reference.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(model.predict_noiseless(Xs)[1], reference.predict_noiseless(Xs)[1], atol=1e-10)
    np.testing.assert_allclose(model.predict_quantiles(Xs)[0], reference.predict_quantiles(Xs)[0], atol=1e-8)
    np.testing.assert_allclose(model.gradient, reference.gradient, rtol=1e-6, atol=1e-6)


def test_uninformative_prior_gives_titsias_bound(make_kernel):
    X, Y = sine_data(50, d=2, r=2, seed=7)
    first = first_model(make_kernel, X, Y)
    old_Z = np.random.default_rng(0).uniform(-3, 3, (4, 2))
    Kaa = solar_gp.gp.linalg.add_jitter(first.kern.K(old_Z))
    prior = StreamingPrior.uninformative(old_Z, Kaa, output_dim=2)
    streamed = OSGPR(X, Y, first.kern.copy(), first.Z.values, prior=prior, likelihood=first.likelihood.copy())
    assert streamed.log_likelihood() == pytest.approx(first.log_likelihood(), rel=1e-10)
    Xs = sine_data(10, d=2, seed=8)[0]
    np.testing.assert_allclose(streamed.predict(Xs)[0], first.predict(Xs)[0], atol=1e-10)


def streamed_and_batch(kernel, noise=0.05, R=2, num_batches=3):
    """Streaming with fixed hyperparameters and Z kept, and one batch model on all the data."""
    batches = [
        sine_data(30, d=1, r=R, seed=10 + s, low=-3 + 2 * s, high=-1 + 2 * s) for s in range(num_batches)
    ]
    Z = np.linspace(-3, 3, 8)[:, None]
    likelihood = GPy.likelihoods.Gaussian(variance=noise)
    model = OSGPR(*batches[0], kernel.copy(), Z, likelihood=likelihood.copy())
    models = [model]
    for X, Y in batches[1:]:
        models.append(models[-1].update(X, Y))
    X_all, Y_all = (np.vstack(parts) for parts in zip(*batches))
    batch = OSGPR(X_all, Y_all, kernel.copy(), Z, likelihood=likelihood.copy())
    return models, batch


def test_streaming_equals_batch_with_fixed_hyperparameters(small_jitter, make_kernel):
    models, batch = streamed_and_batch(make_kernel(1))
    Xs = np.linspace(-3.5, 3.5, 30)[:, None]
    for ours, theirs in zip(models[-1].predict(Xs), batch.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-7, atol=1e-8)
    for ours, theirs in zip(models[-1].inducing_posterior(), batch.inducing_posterior()):
        np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-7)
    gap = sum(m.log_likelihood() for m in models) - batch.log_likelihood()
    jitter_scale = sum(np.trace(m.prior.Delta) for m in models[1:]) * models[0].output_dim * small_jitter
    assert abs(gap) < 5 * jitter_scale


def test_summed_bound_gap_scales_with_jitter():
    kernel = GPy.kern.RBF(1)
    gaps = []
    for jitter in (1e-10, 1e-9):
        with solar_gp.gp.linalg.jitter(jitter):
            models, batch = streamed_and_batch(kernel)
            gaps.append(sum(m.log_likelihood() for m in models) - batch.log_likelihood())
    assert 5 < gaps[1] / gaps[0] < 20


def test_negative_control_changed_hyperparameters_break_exactness(small_jitter):
    models, batch = streamed_and_batch(GPy.kern.RBF(1))
    changed = models[1].update(np.zeros((0, 1)), np.zeros((0, 2)))
    changed.kern.lengthscale = 0.5
    Xs = np.linspace(-3, 3, 20)[:, None]
    assert np.max(np.abs(changed.predict(Xs)[0] - models[1].predict(Xs)[0])) > 1e-2


def test_empty_batch_leaves_posterior_unchanged(small_jitter, make_kernel):
    model = first_model(make_kernel, *sine_data(40, d=2, r=2, seed=12))
    empty = model.update(np.zeros((0, 2)), np.zeros((0, 2)))
    for ours, theirs in zip(empty.inducing_posterior(), model.inducing_posterior()):
        np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-8)
    np.random.seed(0)
    assert empty.checkgrad()


def test_permuting_inducing_inputs_changes_nothing(make_kernel):
    model = chain(make_kernel, [sine_data(40, d=2, r=2, seed=s) for s in (13, 14)])[-1]
    rng = np.random.default_rng(0)
    b, a = rng.permutation(model.Z.shape[0]), rng.permutation(model.prior.num_inducing)
    p = model.prior
    permuted_prior = StreamingPrior(
        Z=p.Z[a], Kaa=p.Kaa[np.ix_(a, a)], Delta=p.Delta[np.ix_(a, a)], eta=p.eta[a]
    )
    permuted = OSGPR(
        model.X,
        model.Y,
        model.kern.copy(),
        model.Z.values[b],
        prior=permuted_prior,
        likelihood=model.likelihood.copy(),
    )
    assert permuted.log_likelihood() == pytest.approx(model.log_likelihood(), rel=1e-10)
    Xs = sine_data(10, d=2, seed=15)[0]
    np.testing.assert_allclose(permuted.predict(Xs)[0], model.predict(Xs)[0], atol=1e-10)
    np.testing.assert_allclose(
        permuted.gradient[b.size * 2 :], model.gradient[b.size * 2 :], rtol=1e-6, atol=1e-8
    )


# ---------------------------------------------------------------- the hand-on and the GPy contract


def test_streaming_prior_is_frozen_picklable_and_in_closed_form():
    model = first_model(lambda d: GPy.kern.RBF(d, ARD=True), *sine_data(40, d=2, r=2, seed=16))
    model.optimize(max_iters=50)
    prior = model.streaming_prior()
    with pytest.raises(ValueError):
        prior.Delta[0, 0] = 1.0
    with pytest.raises(AttributeError):
        prior.eta = np.zeros_like(prior.eta)
    clone = pickle.loads(pickle.dumps(prior))
    np.testing.assert_array_equal(clone.Delta, prior.Delta)
    assert clone.constant == prior.constant and not clone.Delta.flags.writeable
    # Natural parameters: S_b^-1 = Kbb^-1 + Delta and m_b = S_b eta, with S_b = Kbb T^-1 Kbb.
    m_b, S_b = prior.mean_and_covariance()
    Kbb = prior.Kaa
    Kbf, s2 = model.kern.K(model.Z.values, model.X), model.likelihood.variance.item()
    T = Kbb + Kbf @ Kbf.T / s2
    np.testing.assert_allclose(S_b, Kbb @ np.linalg.solve(T, Kbb), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(m_b, Kbb @ np.linalg.solve(T, Kbf @ model.Y / s2), rtol=1e-6, atol=1e-9)
    assert np.linalg.eigvalsh(prior.Delta).min() >= -1e-8 * np.abs(prior.Delta).max()
    # const = -1/2 m' S^-1 m + R/2 (log|Ka'| - log|S_a|), per output column.
    R = prior.output_dim
    expected = -0.5 * np.trace(m_b.T @ np.linalg.solve(S_b, m_b)) + 0.5 * R * (
        np.linalg.slogdet(Kbb)[1] - np.linalg.slogdet(S_b)[1]
    )
    assert prior.constant == pytest.approx(expected, rel=1e-6)


def test_update_copies_parameters_and_defaults_z():
    model = first_model(lambda d: GPy.kern.RBF(d, ARD=True), *sine_data(30, d=2, seed=17))
    model.kern.lengthscale.fix()
    nxt = model.update(*sine_data(20, d=2, seed=18))
    np.testing.assert_array_equal(nxt.Z, model.Z)
    np.testing.assert_array_equal(nxt.kern.param_array, model.kern.param_array)
    assert nxt.kern.lengthscale.is_fixed
    nxt.kern.variance = 7.0
    nxt.Z[0, 0] = 99.0
    assert model.kern.variance.item() != 7.0 and model.Z[0, 0] != 99.0
    other = model.update(*sine_data(20, d=2, seed=19), Z=np.zeros((3, 2)))
    assert other.Z.shape == (3, 2) and other.num_old_inducing == model.Z.shape[0]


def test_prediction_does_no_work_on_training_data():
    X, Y = sine_data(137, d=2, r=2, seed=20)
    model = first_model(lambda d: GPy.kern.RBF(d, ARD=True), X, Y)
    shapes = []
    original_K = model.kern.K

    def recording_K(X1, X2=None):
        shapes.append((np.shape(X1)[0], None if X2 is None else np.shape(X2)[0]))
        return original_K(X1, X2)

    model.kern.K = recording_K
    model.predict(sine_data(9, d=2, seed=21)[0])
    assert shapes and all(137 not in shape for shape in shapes)


def test_model_pickles_and_prints():
    model = chain(lambda d: GPy.kern.RBF(d), [sine_data(30, d=2, seed=s) for s in (22, 23)])[-1]
    clone = pickle.loads(pickle.dumps(model))
    Xs = sine_data(5, d=2, seed=24)[0]
    np.testing.assert_allclose(clone.predict(Xs)[0], model.predict(Xs)[0])
    assert "inducing" in str(model) and "Gaussian_noise.variance" in str(model)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("X", np.zeros(10), "X must be a 2-D"),
        ("Y", np.zeros((9, 1)), "same number of rows"),
        ("Y", np.zeros((10, 1, 1)), "Y must be a 2-D"),
        ("Z", np.zeros((3, 3)), "Z must have 2 column"),
        ("Z", np.zeros((0, 2)), "Z is empty"),
        ("X", np.full((10, 2), np.nan), "X contains"),
        ("Y", np.full((10, 1), np.inf), "Y contains"),
        ("Z", np.array([[0.0, np.nan]]), "Z contains"),
        ("X", np.zeros((0, 2)), "X is empty"),
    ],
)
def test_bad_input_names_the_argument(field, value, message):
    args = {"X": np.zeros((10, 2)), "Y": np.zeros((10, 1)), "Z": np.zeros((3, 2))}
    args[field] = value
    if field == "X" and value.shape[:1] == (0,):
        args["Y"] = np.zeros((0, 1))
    with pytest.raises(ValueError, match=message):
        OSGPR(args["X"], args["Y"], GPy.kern.RBF(2), args["Z"])


def test_bad_prior_and_kernel_are_rejected():
    model = first_model(lambda d: GPy.kern.RBF(d), *sine_data(20, d=2, r=2, seed=25))
    prior = model.streaming_prior()
    with pytest.raises(ValueError, match="prior has input dimension 2 but X has 3"):
        OSGPR(np.zeros((4, 3)), np.zeros((4, 2)), GPy.kern.RBF(3), np.zeros((2, 3)), prior=prior)
    with pytest.raises(ValueError, match="prior has 2 output"):
        OSGPR(np.zeros((4, 2)), np.zeros((4, 1)), GPy.kern.RBF(2), np.zeros((2, 2)), prior=prior)
    with pytest.raises(ValueError, match="prior must be a StreamingPrior"):
        OSGPR(np.zeros((4, 2)), np.zeros((4, 2)), GPy.kern.RBF(2), np.zeros((2, 2)), prior="old")
    with pytest.raises(ValueError, match="kernel has input_dim 3"):
        OSGPR(np.zeros((4, 2)), np.zeros((4, 2)), GPy.kern.RBF(3), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="Gaussian"):
        OSGPR(
            np.zeros((4, 2)),
            np.zeros((4, 2)),
            GPy.kern.RBF(2),
            np.zeros((2, 2)),
            likelihood=GPy.likelihoods.Bernoulli(),
        )
    with pytest.raises(ValueError, match="X must be a 2-D"):
        model.update(np.zeros(4), np.zeros((4, 2)))


@pytest.mark.parametrize(
    "Xnew, message",
    [
        (np.array([[0.0, np.nan]]), "Xnew contains NaN"),
        (np.array([[np.inf, 0.0]]), "Xnew contains NaN or infinite"),
        (np.zeros((2, 3)), "Xnew must have 2 columns"),
        (np.zeros(2), "Xnew must be a 2-D"),
    ],
)
def test_predict_refuses_bad_queries(Xnew, message):
    model = first_model(lambda d: GPy.kern.RBF(d), *sine_data(20, d=2, r=2, seed=26))
    for predict in (model.predict, model.predict_noiseless, model.predict_quantiles):
        with pytest.raises(ValueError, match=message):
            predict(Xnew)
