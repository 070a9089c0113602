"""Tests for ``PredictorSnapshot``: equality with ``mixture_predict``, immutability, pickling."""

import functools
import pickle
import threading
import warnings

import GPy
import numpy as np
import pytest

from solar_gp.local.mixture import WEIGHTING_RULES, mixture_predict
from solar_gp.local.snapshot import PredictorSnapshot, RBFKernels

TOL = {"rtol": 1e-10, "atol": 1e-10}
RULE_OPTIONS = {rule: {"top_k": 2} if rule == "top_k" else {} for rule in WEIGHTING_RULES}


KERNELS = {
    "rbf": None,
    "matern52": lambda k: GPy.kern.Matern52(3, variance=1.0 + k, lengthscale=[1.0, 0.7, 1.3], ARD=True),
    "rbf+linear": lambda k: GPy.kern.RBF(3, ARD=True) + GPy.kern.Linear(3),
    "mixed": lambda k: GPy.kern.RBF(3) if k else GPy.kern.Matern32(3),
    "rbf-active-dims": lambda k: GPy.kern.RBF(2, active_dims=[0, 2]),
}
FALLBACK_KERNELS = [name for name in KERNELS if name != "rbf"]


def rbf(input_dim, rng, ard):
    lengthscale = rng.uniform(0.5, 2.0, size=input_dim) if ard else rng.uniform(0.5, 2.0)
    return GPy.kern.RBF(input_dim, variance=rng.uniform(0.5, 2.0), lengthscale=lengthscale, ARD=ard)


def local_models(rng, num_models, num_outputs, *, input_dim=3, kernel=None, num_inducing=(4, 9, 6)):
    """Seeded sparse GPs around different centers, RBF kernels alternately ARD, differing M_k."""
    kernel = kernel or (lambda k: rbf(input_dim, rng, ard=k % 2 == 0))
    models, centers = [], rng.normal(scale=2.0, size=(num_models, input_dim))
    for k in range(num_models):
        X = centers[k] + rng.normal(size=(30, input_dim))
        Y = np.sin(X @ rng.normal(size=(input_dim, num_outputs))) + 0.05 * rng.normal(size=(30, num_outputs))
        Z = X[: num_inducing[k % len(num_inducing)]].copy()
        model = GPy.models.SparseGPRegression(X, Y, kernel(k), Z=Z)
        model.likelihood.variance = rng.uniform(0.01, 0.1)
        models.append(model)
    return models, centers, rng.uniform(0.3, 1.5, size=input_dim)


@functools.cache
def shared_models(num_outputs, kernel="rbf", num_models=7):
    """``local_models`` built once per configuration (GPy models are slow to build); do not mutate."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Your kernel has a different input dimension")
        return local_models(
            np.random.default_rng(num_outputs), num_models, num_outputs, kernel=KERNELS[kernel]
        )


def first(num_models, num_outputs, kernel="rbf"):
    """The first ``num_models`` shared models, their centers and W."""
    models, centers, W = shared_models(num_outputs, kernel)
    return models[:num_models], centers[:num_models], W


def queries(rng, centers, num):
    return centers[rng.integers(len(centers), size=num)] + rng.normal(scale=1.5, size=(num, centers.shape[1]))


def assert_matches_reference(snapshot, models, centers, W, X, **options):
    mean, var = snapshot.predict(X)
    expected_mean, expected_var = mixture_predict(models, centers, W, X, **options)
    assert mean.shape == var.shape == expected_mean.shape
    np.testing.assert_allclose(mean, expected_mean, **TOL)
    np.testing.assert_allclose(var, expected_var, **TOL)


@pytest.mark.parametrize("num_queries", [1, 1000])
@pytest.mark.parametrize("num_outputs", [1, 4])
@pytest.mark.parametrize("num_models", [1, 3, 7])
def test_rbf_snapshot_equals_reference(num_models, num_outputs, num_queries):
    models, centers, W = first(num_models, num_outputs)
    snapshot = PredictorSnapshot.from_models(models, centers, W)
    assert snapshot.numpy_only
    X = queries(np.random.default_rng(num_queries), centers, num_queries)
    assert_matches_reference(snapshot, models, centers, W, X)


@pytest.mark.parametrize("num_queries", [1, 200])
@pytest.mark.parametrize("rule", WEIGHTING_RULES)
def test_every_weighting_rule_equals_reference(rule, num_queries):
    models, centers, W = first(5, 2)
    snapshot = PredictorSnapshot.from_models(models, centers, W, weighting=rule, **RULE_OPTIONS[rule])
    X = queries(np.random.default_rng(num_queries), centers, num_queries)
    assert_matches_reference(snapshot, models, centers, W, X, weighting=rule, **RULE_OPTIONS[rule])


@pytest.mark.parametrize("num_queries", [1, 200])
@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
def test_latent_weighting_equals_reference(kernel, num_queries):
    models, centers, W = first(5, 2, kernel)
    options = {"weighting": "precision", "weighting_variance": "latent"}
    snapshot = PredictorSnapshot.from_models(models, centers, W, **options)
    assert snapshot.weighting_variance == "latent"
    X = queries(np.random.default_rng(num_queries), centers, num_queries)
    assert_matches_reference(snapshot, models, centers, W, X, **options)


def test_latent_weights_do_not_depend_on_the_models_noise():
    """Only the mixture's variance moves with the noise variances under "latent"; under "predictive"
    the mean moves too."""
    models, centers, W = first(4, 2)
    arrays = {**rbf_arrays(models), "centers": centers, "W": W, "weighting": "precision"}
    del arrays["noise_variance"]
    X = queries(np.random.default_rng(3), centers, 50)
    noises = (np.full(4, 1e-3), np.array([1e-3, 0.5, 1e-6, 0.02]))
    latent = [
        PredictorSnapshot(noise_variance=n, weighting_variance="latent", **arrays).predict(X) for n in noises
    ]
    predictive = [PredictorSnapshot(noise_variance=n, **arrays).predict(X) for n in noises]
    np.testing.assert_allclose(latent[0][0], latent[1][0], rtol=1e-12, atol=1e-14)
    assert not np.allclose(latent[0][1], latent[1][1])
    assert not np.allclose(predictive[0][0], predictive[1][0])
    with pytest.raises(ValueError, match="weighting_variance must be one of"):
        PredictorSnapshot(noise_variance=noises[0], weighting_variance="noise", **arrays)


@pytest.mark.parametrize("kernel", FALLBACK_KERNELS)
@pytest.mark.parametrize("num_queries", [1, 300])
def test_fallback_kernels_equal_reference(kernel, num_queries):
    models, centers, W = first(3, 2, kernel)
    snapshot = PredictorSnapshot.from_models(models, centers, W)
    assert not snapshot.numpy_only
    X = queries(np.random.default_rng(num_queries), centers, num_queries)
    assert_matches_reference(snapshot, models, centers, W, X)


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
@pytest.mark.parametrize("num_queries", [1, 200])
def test_fallback_expert_and_output_scale_equal_reference(kernel, num_queries):
    models, centers, W = first(4, 2, kernel)
    options = {"weighting": "precision", "output_scale": 0.3, "fallback": models[3]}
    snapshot = PredictorSnapshot.from_models(
        models[:3], centers[:3], W, **options, fallback_log_proximity=-2.0
    )
    assert snapshot.num_models == 3 and snapshot.num_inducing.shape == (4,)
    X = queries(np.random.default_rng(num_queries), centers, num_queries)
    assert_matches_reference(
        pickle.loads(pickle.dumps(snapshot)),
        models[:3],
        centers[:3],
        W,
        X,
        **options,
        fallback_log_proximity=-2.0,
    )


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
@pytest.mark.parametrize("num_queries", [1, 200])
def test_fallback_shares_and_offsets_equal_reference(kernel, num_queries):
    models, centers, W = first(5, 2, kernel)
    options = {
        "weighting": "precision",
        "weighting_variance": "latent",
        "fallback": models[4],
        "fallback_log_proximity": -1.5,
        "fallback_shares": [0.0, 0.25, 0.9, 1.0],
        "fallback_offsets": [-3.0, 0.0, 0.5, 2.0],
    }
    snapshot = PredictorSnapshot.from_models(models[:4], centers[:4], W, **options)
    np.testing.assert_array_equal(snapshot.fallback_shares, options["fallback_shares"])
    np.testing.assert_array_equal(snapshot.fallback_offsets, options["fallback_offsets"])
    assert not snapshot.fallback_shares.flags.writeable
    X = queries(np.random.default_rng(num_queries), centers, num_queries)
    restored = pickle.loads(pickle.dumps(snapshot))
    assert_matches_reference(restored, models[:4], centers[:4], W, X, **options)
    with pytest.raises(ValueError, match="fallback_shares must be 4 numbers"):
        PredictorSnapshot.from_models(
            models[:4], centers[:4], W, **(options | {"fallback_shares": [2, 0, 0, 0]})
        )
    with pytest.raises(ValueError, match="need a fallback expert"):
        PredictorSnapshot.from_models(models[:4], centers[:4], W, fallback_shares=[0.5] * 4)
    with pytest.raises(ValueError, match="fallback_offsets need a fallback expert"):
        PredictorSnapshot.from_models(models[:4], centers[:4], W, fallback_offsets=[0.5] * 4)


def test_far_queries_equal_reference():
    models, centers, W = first(4, 2)
    X = np.array([[40.0, -35.0, 20.0], [-60.0, 0.0, 0.0]])  # every w_k underflows in linear space
    snapshot = PredictorSnapshot.from_models(models, centers, W)
    assert_matches_reference(snapshot, models, centers, W, X)
    assert np.all(np.isfinite(snapshot.predict(X)[1]))


def test_single_query_path_equals_batched_path():
    models, centers, W = first(6, 4)
    snapshot = PredictorSnapshot.from_models(models, centers, W)
    X = queries(np.random.default_rng(0), centers, 20)
    mean, var = snapshot.predict(X)
    for n in range(len(X)):
        one_mean, one_var = snapshot.predict(X[n : n + 1])
        np.testing.assert_allclose(one_mean, mean[n : n + 1], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(one_var, var[n : n + 1], rtol=1e-12, atol=1e-14)


def test_results_do_not_alias_scratch_buffers():
    snapshot = PredictorSnapshot.from_models(*first(3, 2))
    X = queries(np.random.default_rng(1), snapshot.centers, 2)
    kept = snapshot.predict(X[:1])
    copies = [a.copy() for a in kept]
    snapshot.predict(X[1:])
    for a, b in zip(kept, copies):
        np.testing.assert_array_equal(a, b)


def test_concurrent_single_queries_from_threads():
    snapshot = PredictorSnapshot.from_models(*first(4, 2))
    X = queries(np.random.default_rng(2), snapshot.centers, 200)
    expected = [snapshot.predict(X[n : n + 1])[0] for n in range(len(X))]
    results = {}

    def work(index):
        rows = range(index, len(X), 4)
        results[index] = [(n, snapshot.predict(X[n : n + 1])[0]) for _ in range(3) for n in rows]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4
    for pairs in results.values():
        for n, mean in pairs:
            np.testing.assert_array_equal(mean, expected[n])


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
def test_pickle_round_trip(kernel):
    models, centers, W = first(3, 2, kernel)
    snapshot = PredictorSnapshot.from_models(models, centers, W, weighting="top_k", top_k=2)
    restored = pickle.loads(pickle.dumps(snapshot))
    X = queries(np.random.default_rng(3), centers, 50)
    for X_ in (X, X[:1]):
        for a, b in zip(snapshot.predict(X_), restored.predict(X_)):
            np.testing.assert_array_equal(a, b)
    assert (restored.weighting, restored.top_k, restored.numpy_only) == ("top_k", 2, kernel == "rbf")
    assert not restored.centers.flags.writeable


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
def test_snapshot_is_immutable_and_independent_of_its_models(kernel):
    rng = np.random.default_rng(17)
    models, centers, W = local_models(rng, 2, 2, kernel=KERNELS[kernel])
    snapshot = PredictorSnapshot.from_models(models, centers, W)
    X = queries(rng, centers, 5)
    before = snapshot.predict(X)
    for name in PredictorSnapshot.__slots__:
        value = getattr(snapshot, name)
        if isinstance(value, np.ndarray):
            assert not value.flags.writeable, name
    with pytest.raises(ValueError):
        snapshot.centers[0, 0] = 1.0
    with pytest.raises(AttributeError, match="immutable"):
        snapshot.weighting = "nearest"
    models[0].kern.lengthscale = 10.0
    models[1].kern.variance = 0.1
    models[0].Z[0, 0] = 5.0
    centers[0] = 100.0
    for a, b in zip(before, snapshot.predict(X)):
        np.testing.assert_array_equal(a, b)


def test_properties():
    models, centers, W = first(3, 4)
    snapshot = PredictorSnapshot.from_models(models, centers, W)
    assert (snapshot.num_models, snapshot.input_dim, snapshot.output_dim) == (3, 3, 4)
    np.testing.assert_array_equal(snapshot.num_inducing, [4, 9, 6])
    np.testing.assert_array_equal(snapshot.centers, centers)
    np.testing.assert_array_equal(snapshot.W, W)
    assert (snapshot.weighting, snapshot.top_k, snapshot.fallback_shares) == ("paper", None, None)


@pytest.mark.parametrize(
    ("X", "match"),
    [
        (np.zeros(3), "X must be"),
        (np.zeros((2, 2)), "X must be"),
        (np.array([[0.0, np.nan, 0.0]]), "NaN"),
        (np.array([[0.0, 0.0, np.inf], [0.0, 0.0, 0.0]]), "NaN or infinite"),
    ],
)
def test_predict_rejects_bad_queries(X, match):
    snapshot = PredictorSnapshot.from_models(*first(2, 1))
    with pytest.raises(ValueError, match=match):
        snapshot.predict(X)


def test_from_models_rejects_unsupported_models():
    models, centers, W = first(2, 1)
    rng = np.random.default_rng(4)
    X, Y = rng.normal(size=(10, 3)), rng.normal(size=(10, 1))
    normalized = GPy.models.SparseGPRegression(X, Y, GPy.kern.RBF(3), Z=X[:3], normalizer=True)
    with pytest.raises(ValueError, match="normalizer"):
        PredictorSnapshot.from_models([models[0], normalized], centers, W)
    with pytest.raises(ValueError, match="one array per center"):
        PredictorSnapshot.from_models(models, centers[:1], W)
    with pytest.raises(ValueError, match="valid rules are"):
        PredictorSnapshot.from_models(models, centers, W, weighting="mean")
    with pytest.raises(ValueError, match="W must be"):
        PredictorSnapshot.from_models(models, centers, W[:2])
    with pytest.raises(ValueError, match="at least one model"):
        PredictorSnapshot.from_models([], np.zeros((0, 3)), W)


def rbf_arrays(models, output_scale=1.0):
    """The constructor's arguments for RBF models, their kernels given as variances and lengthscales."""
    s2 = output_scale**2
    return {
        "Z": [m.Z.values for m in models],
        "woodbury_vector": [m.posterior.woodbury_vector / output_scale for m in models],
        "woodbury_inv": [m.posterior.woodbury_inv / s2 for m in models],
        "noise_variance": [s2 * m.likelihood.variance.item() for m in models],
        "kernels": RBFKernels(
            [s2 * m.kern.variance.item() for m in models],
            [np.broadcast_to(m.kern.lengthscale.values, (3,)) for m in models],
        ),
    }


def test_rbf_kernels_as_arrays_give_the_snapshot_from_models_bit_for_bit():
    models, centers, W = first(4, 2)
    options = {"weighting": "precision", "fallback_log_proximity": -2.0}
    expected = PredictorSnapshot.from_models(
        models[:3], centers[:3], W, output_scale=0.3, fallback=models[3], **options
    )
    snapshot = PredictorSnapshot(centers[:3], W, **rbf_arrays(models, 0.3), **options)
    assert snapshot.numpy_only and repr(snapshot) == repr(expected)
    X = queries(np.random.default_rng(12), centers, 50)
    for x in (X, X[:1]):
        for got, want in zip(snapshot.predict(x), expected.predict(x)):
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(
    "change, match",
    [
        ({"kernels": RBFKernels([1.0, 1.0], np.ones((3, 3)))}, "RBF variances must be 3 positive numbers"),
        ({"kernels": RBFKernels([1.0, 0.0, 1.0], np.ones((3, 3)))}, "RBF variances must be 3 positive"),
        ({"kernels": RBFKernels(np.ones(3), np.ones((3, 2)))}, r"lengthscales must be \[3, 3\] positive"),
        ({"kernels": RBFKernels(np.ones(3), np.full((3, 3), np.nan))}, r"lengthscales must be \[3, 3\]"),
        ({"noise_variance": [0.1, -1.0, 0.1]}, "noise_variance must be 3 positive numbers"),
    ],
)
def test_rbf_kernels_as_arrays_are_checked(change, match):
    models, centers, W = first(3, 1)
    with pytest.raises(ValueError, match=match):
        PredictorSnapshot(centers, W, **{**rbf_arrays(models), **change})
