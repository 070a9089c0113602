"""Tests for the weighting rules (eq. (17) and alternatives) and the mixture moments."""

import GPy
import numpy as np
import pytest

from solar_gp.local.mixture import (
    PUBLISHED_TOP_K,
    VARIANCE_FLOOR,
    WEIGHTING_RULES,
    combine,
    mixture_predict,
    mixture_weights,
)
from solar_gp.local.partition import log_proximity

RULE_OPTIONS = {rule: {"top_k": 2} if rule == "top_k" else {} for rule in WEIGHTING_RULES}

# one query, four local models
W4 = np.array([[1.0, 0.9, 0.8, 0.7]])
V4 = np.array([[1.0, 1.0, 1.0, 0.1]])


def normalised(weights):
    weights = np.asarray(weights, dtype=float)
    return weights / weights.sum()


def normalised_rows(weights):
    return weights / weights.sum(axis=1, keepdims=True)


@pytest.mark.parametrize(
    ("rule", "top_k", "expected"),
    [
        (
            "paper",
            None,
            normalised([1.0 * np.exp(-1.0), 0.9 * np.exp(-1.0), 0.8 * np.exp(-1.0), 0.7 * np.exp(-0.1)]),
        ),
        ("nearest", None, [1.0, 0.0, 0.0, 0.0]),
        ("top_k", 2, normalised([1.0 * np.exp(-1.0), 0.9 * np.exp(-1.0), 0.0, 0.0])),
        # the published code keeps the 3 largest w / V, here models 3, 0 and 1
        ("inverse_variance", None, normalised([1.0, 0.9, 0.0, 7.0])),
        ("inverse_variance", 2, normalised([1.0, 0.0, 0.0, 7.0])),
        ("precision", None, normalised([1.0, 0.9, 0.8, 7.0])),
    ],
)
def test_rules_on_hand_computed_weights(rule, top_k, expected):
    p = mixture_weights(np.log(W4), V4, rule, top_k=top_k)
    np.testing.assert_allclose(p, [expected], rtol=1e-14, atol=1e-300)


def test_inverse_variance_defaults_to_the_published_three_models():
    assert PUBLISHED_TOP_K == 3
    p = mixture_weights(np.log(W4), V4, "inverse_variance")
    assert np.count_nonzero(p) == 3


def test_top_k_keeps_models_tied_with_the_kth():
    p = mixture_weights(np.log([[0.5, 0.1, 0.5]]), np.ones((1, 3)), "top_k", top_k=1)
    np.testing.assert_allclose(p, [[0.5, 0.0, 0.5]], rtol=1e-15)


def test_top_k_covering_all_models_is_the_paper_rule():
    rng = np.random.default_rng(0)
    log_w, var = -rng.uniform(0, 5, size=(6, 4)), rng.uniform(0.1, 2.0, size=(6, 4))
    np.testing.assert_allclose(
        mixture_weights(log_w, var, "top_k", top_k=4), mixture_weights(log_w, var, "paper"), rtol=1e-14
    )


@pytest.mark.parametrize("rule", WEIGHTING_RULES)
def test_weights_are_a_distribution(rule):
    rng = np.random.default_rng(1)
    log_w, var = -rng.uniform(0, 30, size=(50, 5)), rng.uniform(1e-3, 3.0, size=(50, 5))
    p = mixture_weights(log_w, var, rule, **RULE_OPTIONS[rule])
    assert p.shape == (50, 5)
    assert np.all(p >= 0)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=1e-14)


@pytest.mark.parametrize("rule", WEIGHTING_RULES)
def test_weights_stay_finite_when_every_proximity_underflows(rule):
    log_w = np.array([[-2000.0, -2001.0, -2003.0], [-1e6, -1e6 - 2.0, -1e6 - 1.0]])
    assert np.all(np.exp(log_w) == 0.0)
    var = np.full_like(log_w, 0.5)
    p = mixture_weights(log_w, var, rule, **RULE_OPTIONS[rule])
    expected = mixture_weights(log_w - log_w.max(axis=1, keepdims=True), var, rule, **RULE_OPTIONS[rule])
    np.testing.assert_allclose(p, expected, rtol=1e-12)
    assert p[0, 0] > p[0, 1] > 0.0 or rule == "nearest"


def test_precision_is_invariant_to_output_units_and_the_paper_rule_is_not():
    log_w, var = np.log(W4), V4
    for scale in (1e-3, 1e3):
        np.testing.assert_allclose(
            mixture_weights(log_w, scale * var, "precision"), mixture_weights(log_w, var, "precision")
        )
    assert not np.allclose(mixture_weights(log_w, 1e3 * var, "paper"), mixture_weights(log_w, var, "paper"))


@pytest.mark.parametrize(
    ("rule", "top_k", "match"),
    [
        ("softmax", None, "valid rules are"),
        ("top_k", None, "requires top_k"),
        ("paper", 2, "top_k is used by"),
        ("top_k", 0, "top_k must be a positive integer"),
        ("top_k", 1.5, "top_k must be a positive integer"),
    ],
)
def test_rule_errors(rule, top_k, match):
    with pytest.raises(ValueError, match=match):
        mixture_weights(np.zeros((1, 2)), np.ones((1, 2)), rule, top_k=top_k)


@pytest.mark.parametrize(
    ("log_w", "var", "match"),
    [
        (np.zeros(3), np.ones(3), "log_w must be"),
        (np.zeros((1, 0)), np.ones((1, 0)), "log_w must be"),
        (np.zeros((1, 2)), np.ones((2, 1)), "var must have the shape"),
        (np.array([[0.0, np.nan]]), np.ones((1, 2)), "NaN"),
        (np.array([[0.0, np.inf]]), np.ones((1, 2)), r"\+inf"),
        (np.array([[-np.inf, -np.inf]]), np.ones((1, 2)), "finite entry"),
        (np.zeros((1, 2)), np.array([[1.0, 0.0]]), "var must be finite and positive"),
        (np.zeros((1, 2)), np.array([[1.0, np.nan]]), "var must be finite and positive"),
    ],
)
def test_weight_input_errors(log_w, var, match):
    with pytest.raises(ValueError, match=match):
        mixture_weights(log_w, var)


@pytest.mark.parametrize("shared_variance", [False, True])
def test_combine_matches_the_mixture_moments(shared_variance):
    rng = np.random.default_rng(3)
    K, N, R = 4, 7, 3
    p = rng.dirichlet(np.ones(K), size=N)  # [N, K]
    means = rng.normal(size=(K, N, R))
    variances = rng.uniform(0.1, 1.0, size=(K, N, 1 if shared_variance else R))
    mean, var = combine(p, means, variances)
    v = np.broadcast_to(variances, means.shape)
    expected_mean = np.array(
        [[sum(p[n, k] * means[k, n, r] for k in range(K)) for r in range(R)] for n in range(N)]
    )
    expected_second = np.einsum("nk,knr->nr", p, v + means**2)
    np.testing.assert_allclose(mean, expected_mean, rtol=1e-13)
    np.testing.assert_allclose(var, expected_second - expected_mean**2, rtol=1e-10)


def test_combine_with_one_active_model_returns_its_moments():
    means, variances = np.array([[[1.0, 2.0]], [[5.0, -3.0]]]), np.array([[[0.1, 0.2]], [[0.3, 0.4]]])
    mean, var = combine(np.array([[0.0, 1.0]]), means, variances)
    np.testing.assert_array_equal(mean, [[5.0, -3.0]])
    np.testing.assert_allclose(var, [[0.3, 0.4]], rtol=1e-15)


def test_combine_floors_the_variance():
    _, var = combine(np.array([[0.5, 0.5]]), np.ones((2, 1, 1)), np.zeros((2, 1, 1)))
    np.testing.assert_array_equal(var, [[VARIANCE_FLOOR]])


@pytest.mark.parametrize(
    ("p", "means", "variances", "match"),
    [
        (np.ones((1, 2)), np.ones((2, 1)), np.ones((2, 1)), "means must be"),
        (np.ones((2, 1)), np.ones((2, 1, 3)), np.ones((2, 1, 3)), "p must be"),
        (np.ones((1, 2)), np.ones((2, 1, 3)), np.ones((2, 1, 2)), "variances must broadcast"),
        (np.ones((1, 2)), np.ones((2, 1, 3)), -np.ones((2, 1, 3)), "non-negative"),
    ],
)
def test_combine_errors(p, means, variances, match):
    with pytest.raises(ValueError, match=match):
        combine(p, means, variances)


def sparse_gp(rng, offset, num_outputs=2):
    X = rng.normal(size=(20, 2)) + offset
    Y = np.sin(X).sum(axis=1, keepdims=True) + rng.normal(scale=0.1, size=(20, num_outputs))
    return GPy.models.SparseGPRegression(X, Y, GPy.kern.RBF(2, ARD=True), Z=X[:5].copy())


def two_experts(rng):
    """Two sparse GPs about (0, 0) and (2, 2), the second with a larger noise variance; their centers, W."""
    models = [sparse_gp(rng, 0.0), sparse_gp(rng, 2.0)]
    models[1].likelihood.variance = 0.3  # a model that leaves more of its data unexplained
    return models, np.array([[0.0, 0.0], [2.0, 2.0]]), np.ones(2)


@pytest.mark.parametrize("weighting_variance", ["predictive", "latent"])
def test_mixture_predict_composes_local_predictions(weighting_variance):
    """The rule weighs each model by its predictive variance, or by its variance of f under "latent";
    the mixture's variance is made of the predictive variances either way."""
    rng = np.random.default_rng(4)
    models, centers, W = two_experts(rng)
    X = rng.normal(size=(6, 2)) + 1.0
    mean, var = mixture_predict(
        models, centers, W, X, weighting="precision", weighting_variance=weighting_variance
    )
    latent = [m.predict(X, include_likelihood=False) for m in models]  # means [N, R], variances [N, 1]
    mu = np.stack([m for m, _ in latent])
    f = np.stack([np.broadcast_to(v, m.shape) for m, v in latent])
    v = f + np.array([m.likelihood.variance.item() for m in models])[:, None, None]
    weighed = (f if weighting_variance == "latent" else v).mean(axis=2).T
    p = normalised_rows(np.exp(log_proximity(X, centers, W)) / weighed)
    expected_mean = np.einsum("nk,knr->nr", p, mu)
    np.testing.assert_allclose(mean, expected_mean, rtol=1e-12)
    np.testing.assert_allclose(var, np.einsum("nk,knr->nr", p, v + mu**2) - expected_mean**2, rtol=1e-9)


def test_the_weighting_variance_changes_the_mixture_and_is_checked():
    rng = np.random.default_rng(4)
    models, centers, W = two_experts(rng)
    X = rng.normal(size=(6, 2)) + 1.0
    latent_mean, _ = mixture_predict(
        models, centers, W, X, weighting="precision", weighting_variance="latent"
    )
    predictive_mean, _ = mixture_predict(models, centers, W, X, weighting="precision")
    assert not np.allclose(predictive_mean, latent_mean, rtol=1e-6, atol=0)
    with pytest.raises(ValueError, match=r"weighting_variance must be one of \('predictive', 'latent'\)"):
        mixture_predict(models, centers, W, X, weighting_variance="noise")


def test_mixture_predict_of_one_model_is_its_prediction():
    rng = np.random.default_rng(5)
    model = sparse_gp(rng, 0.0, num_outputs=3)
    X = rng.normal(size=(4, 2))
    mean, var = mixture_predict([model], np.zeros((1, 2)), np.ones(2), X)
    expected_mean, expected_var = model.predict(X)
    np.testing.assert_allclose(mean, expected_mean, rtol=1e-14)
    np.testing.assert_allclose(var, np.broadcast_to(expected_var, mean.shape), rtol=1e-14)


def test_mixture_predict_rejects_a_model_count_mismatch():
    rng = np.random.default_rng(6)
    with pytest.raises(ValueError, match="got 1 models for 2 centers"):
        mixture_predict([sparse_gp(rng, 0.0)], np.zeros((2, 2)), np.ones(2), np.zeros((1, 2)))


def test_mixture_predict_with_a_fallback_expert_and_an_output_scale():
    """The fallback is one more expert of constant proximity; the scale multiplies means and stds."""
    rng = np.random.default_rng(7)
    models, centers, W = (
        [sparse_gp(rng, 0.0), sparse_gp(rng, 2.0)],
        np.array([[0.0, 0.0], [2.0, 2.0]]),
        np.ones(2),
    )
    fallback, log_w_fallback, scale = sparse_gp(rng, 1.0), -1.5, 8.0
    X = rng.normal(size=(6, 2)) + 1.0
    mean, var = mixture_predict(
        models,
        centers,
        W,
        X,
        weighting="precision",
        output_scale=scale,
        fallback=fallback,
        fallback_log_proximity=log_w_fallback,
    )
    experts = [*models, fallback]
    log_w = np.hstack([log_proximity(X, centers, W), np.full((6, 1), log_w_fallback)])
    expected_mean, expected_var = mixture_predict(
        experts, np.vstack([centers, [[0.0, 0.0]]]), W, X, weighting="precision"
    )
    local = [m.predict(X) for m in experts]
    p = normalised_rows(np.exp(log_w) / np.hstack([v for _, v in local]))
    mu = np.stack([m for m, _ in local])
    np.testing.assert_allclose(mean, scale * np.einsum("nk,knr->nr", p, mu), rtol=1e-12)
    assert not np.allclose(mean, scale * expected_mean)  # the fallback's proximity is not a center's
    with pytest.raises(ValueError, match="fallback_log_proximity"):
        mixture_predict(models, centers, W, X, fallback=fallback, fallback_log_proximity=-np.inf)


def test_fallback_shares_blend_each_local_prediction_with_the_fallback_expert():
    """Handing a share b_k of model k's weight to the fallback is the mixture of the blends
    ``b_k N(fallback) + (1 - b_k) N(model k)``, each weighted by the rule's p_k."""
    rng = np.random.default_rng(11)
    models, centers, W = (
        [sparse_gp(rng, 0.0), sparse_gp(rng, 2.0), sparse_gp(rng, -1.0)],
        np.array([[0.0, 0.0], [2.0, 2.0], [-1.0, -1.0]]),
        np.ones(2),
    )
    fallback, shares = sparse_gp(rng, 1.0), np.array([0.0, 0.7, 1.0])
    X = rng.normal(size=(8, 2)) + 0.5
    options = dict(weighting="precision", fallback=fallback, fallback_log_proximity=-1.0)
    mean, var = mixture_predict(models, centers, W, X, **options, fallback_shares=shares)
    predictions = [m.predict(X) for m in [*models, fallback]]
    log_w = np.hstack([log_proximity(X, centers, W), np.full((8, 1), -1.0)])
    p = normalised_rows(np.exp(log_w) / np.hstack([v for _, v in predictions]))
    (mu_f, v_f), b = predictions[-1], shares[:, None, None]
    v_f = np.broadcast_to(v_f, mu_f.shape)
    mu = np.stack([m for m, _ in predictions[:-1]])
    v = np.stack([np.broadcast_to(s, m.shape) for m, s in predictions[:-1]])
    blended_mean = (1 - b) * mu + b * mu_f
    blended_var = (1 - b) * v + b * v_f + b * (1 - b) * (mu - mu_f) ** 2
    expected = combine(p, np.concatenate([blended_mean, mu_f[None]]), np.concatenate([blended_var, [v_f]]))
    np.testing.assert_allclose(mean, expected[0], rtol=1e-12)
    np.testing.assert_allclose(var, expected[1], rtol=1e-12)
    unshared = mixture_predict(models, centers, W, X, **options)
    np.testing.assert_allclose(
        mixture_predict(models, centers, W, X, **options, fallback_shares=np.zeros(3))[0], unshared[0]
    )
    assert not np.allclose(mean, unshared[0])


def test_fallback_shares_are_checked():
    rng = np.random.default_rng(12)
    models, centers, W = [sparse_gp(rng, 0.0)], np.zeros((1, 2)), np.ones(2)
    X = rng.normal(size=(3, 2))
    with pytest.raises(ValueError, match="fallback expert"):
        mixture_predict(models, centers, W, X, fallback_shares=[0.5])
    options = dict(fallback=sparse_gp(rng, 1.0), fallback_log_proximity=-1.0)
    for shares in ([1.5], [0.2, 0.3], [np.nan]):
        with pytest.raises(ValueError, match="fallback_shares must be 1 numbers in"):
            mixture_predict(models, centers, W, X, **options, fallback_shares=shares)


def test_fallback_offsets_move_the_fallbacks_log_proximity_by_the_nearest_local_model():
    rng = np.random.default_rng(13)
    models, centers, W = (
        [sparse_gp(rng, 0.0), sparse_gp(rng, 2.0), sparse_gp(rng, -1.0)],
        np.array([[0.0, 0.0], [2.0, 2.0], [-1.0, -1.0]]),
        np.ones(2),
    )
    fallback, offsets = sparse_gp(rng, 1.0), np.array([-2.0, 0.0, 1.5])
    X = rng.normal(size=(9, 2)) + 0.5
    options = dict(weighting="precision", fallback=fallback)
    moved = mixture_predict(
        models, centers, W, X, **options, fallback_log_proximity=-1.0, fallback_offsets=offsets
    )
    nearest = np.argmax(log_proximity(X, centers, W), axis=1)
    assert len(set(nearest)) == 3
    for k in range(3):
        at = nearest == k
        expected = mixture_predict(
            models, centers, W, X[at], **options, fallback_log_proximity=-1.0 + offsets[k]
        )
        np.testing.assert_allclose(moved[0][at], expected[0], rtol=1e-12)
        np.testing.assert_allclose(moved[1][at], expected[1], rtol=1e-12)
    with pytest.raises(ValueError, match="fallback_offsets must be 3 finite numbers"):
        mixture_predict(
            models, centers, W, X, **options, fallback_log_proximity=-1.0, fallback_offsets=[0, np.inf, 0]
        )
    with pytest.raises(ValueError, match="offsets of a fallback expert"):
        mixture_predict(models, centers, W, X, fallback_offsets=offsets)
