"""Weighting rules that combine the predictions of K local models (eq. (17) and alternatives).

A query ``x`` has a proximity ``w_k`` (eq. (11)) to each local model and a predictive variance ``V_k``
under it. A weighting rule turns these into mixture weights ``p_k`` (non-negative, summing to one), and
the combined prediction is the moment-matched mixture ``sum_k p_k N(mu_k, v_k)``.

Rules (``WEIGHTING_RULES``):

``"paper"``
    eq. (17): ``p_k ∝ w_k exp(-V_k)``.
``"nearest"``
    all weight on the model of largest ``w_k``; the simplest rule of §III-4.
``"top_k"``
    eq. (17) restricted to the ``top_k`` models of largest ``w_k``.
``"inverse_variance"``
    the rule of the published SOLAR-GP code (``LocalModels.prediction`` in ucsdarclab/SOLAR-GP):
    ``p_k ∝ w_k / V_k`` over the ``top_k`` (default 3) models with the largest ``w_k / V_k``.
``"precision"``
    ``p_k ∝ w_k / V_k`` over all models: proximity acts as a prior responsibility and the predictive
    precision ``1 / V_k`` as the confidence of each expert, the weighting that minimises the variance of
    a combination of independent estimates. Unlike ``exp(-V_k)`` it is invariant to the units of the
    outputs (rescaling ``y`` rescales every ``V_k`` alike and leaves ``p`` unchanged), and unlike the
    published rule it has no hard cut-off, so the combined prediction is continuous in ``x``.

All rules are computed from ``log w_k`` with a log-sum-exp normalisation, so queries far from every
center (where each ``w_k`` underflows to ``0``) still get well-defined weights. Models tied with the
k-th largest are kept by the restricted rules.

Which variance ``V_k`` the rules weigh by (``WEIGHTING_VARIANCES``):

``"predictive"``
    the variance of a new output, ``V_k = var_k f(x) + noise_k``: eq. (17) as published.
``"latent"``
    the variance of the function alone, ``V_k = var_k f(x)``: how well expert k knows f at x. The noise
    of the data is the same whichever expert predicts; an expert's noise estimate says how much of its
    data it did not explain, and one fitted to few pairs that set it too low gained weight in its
    region by it under ``"predictive"``.

The mixture's own variance is that of the predictive densities either way (noise included).

A fallback expert (one more model, of a constant log proximity) can also take a share of each local
model's weight (``fallback_shares``, see :func:`shared_weights`), and its log proximity can depend on
which local model is nearest to the query (``fallback_offsets``, see :func:`fallback_log_proximities`).
"""

import numpy as np

from solar_gp.local.partition import log_proximity
from solar_gp.validation import check_choice

WEIGHTING_RULES = ("paper", "nearest", "top_k", "inverse_variance", "precision")

WEIGHTING_VARIANCES = ("predictive", "latent")
"""The variance the weighting rules weigh each expert by: of a new output, or of the function alone."""

PUBLISHED_TOP_K = 3
"""Number of models the published code's ``"inverse_variance"`` rule combines."""

VARIANCE_FLOOR = 1e-15
"""Smallest variance reported, as in GPy's ``Posterior._raw_predict``."""


def mixture_weights(log_w, var, rule="paper", *, top_k=None):
    """Mixture weights of the local models for each query.

    :param log_w: log proximities ``log w_k`` of eq. (11), ``[N, K]``
    :param var: the variance ``V_k`` of each model at each query (mean over outputs; predictive or
        latent, see the module docstring), ``[N, K]``
    :param rule: one of ``WEIGHTING_RULES`` (see the module docstring)
    :param top_k: number of models combined: required by ``"top_k"``, optional for
        ``"inverse_variance"`` (default ``PUBLISHED_TOP_K``), not accepted by the other rules
    :returns: weights ``p``, rows summing to one, ``[N, K]``
    """
    top_k = check_rule(rule, top_k)
    log_w = np.asarray(log_w, dtype=float)
    var = np.asarray(var, dtype=float)
    if log_w.ndim != 2 or log_w.shape[1] == 0:
        raise ValueError(f"log_w must be [N, K] with K >= 1, got shape {log_w.shape}")
    if var.shape != log_w.shape:
        raise ValueError(f"var must have the shape of log_w {log_w.shape}, got {var.shape}")
    if np.any(np.isnan(log_w)) or np.any(log_w == np.inf):
        raise ValueError("log_w must not contain NaN or +inf")
    if not np.all(np.isfinite(log_w.max(axis=1))):
        raise ValueError("every row of log_w needs a finite entry (some w_k > 0)")
    if not np.all(np.isfinite(var)) or np.any(var <= 0):
        raise ValueError("var must be finite and positive")
    return _weights(log_w, var, rule, top_k)


def combine(p, means, variances):
    """Mean and variance of the mixture ``sum_k p_k N(mu_k, v_k)``, per query and output.

    ``mean = sum_k p_k mu_k`` and ``var = sum_k p_k (v_k + (mu_k - mean)**2)``, floored at
    ``VARIANCE_FLOOR``.

    :param p: mixture weights, ``[N, K]``
    :param means: local predictive means, ``[K, N, R]``
    :param variances: local predictive variances, ``[K, N, R]`` or broadcastable to it
    :returns: ``(mean, var)``, each ``[N, R]``
    """
    p = np.asarray(p, dtype=float)
    means = np.asarray(means, dtype=float)
    if means.ndim != 3:
        raise ValueError(f"means must be [K, N, R], got shape {means.shape}")
    if p.shape != means.shape[:2][::-1]:
        raise ValueError(f"p must be [N, K] = {means.shape[:2][::-1]}, got shape {p.shape}")
    try:
        variances = np.broadcast_to(np.asarray(variances, dtype=float), means.shape)
    except ValueError:
        raise ValueError(
            f"variances must broadcast to the shape of means {means.shape}, got {np.shape(variances)}"
        ) from None
    if np.any(variances < 0):
        raise ValueError("variances must be non-negative")
    return _moments(p, means.transpose(1, 0, 2), variances.transpose(1, 0, 2))


def mixture_predict(
    models,
    centers,
    W,
    X,
    *,
    weighting="paper",
    top_k=None,
    weighting_variance="predictive",
    output_scale=1.0,
    output_offset=None,
    fallback=None,
    fallback_log_proximity=None,
    fallback_shares=None,
    fallback_offsets=None,
):
    """Reference local-model prediction: each model's ``predict``, weighted and combined.

    This is the plain composition of GPy predictions, ``log_proximity``, ``mixture_weights`` and
    ``combine`` that :class:`~solar_gp.local.snapshot.PredictorSnapshot` reproduces quickly.

    :param models: K GPy models with Gaussian likelihoods, or :class:`~solar_gp.gp.lazy.LazyOSGPR`;
        ``predict(X, include_likelihood=False)`` gives the variance of f, and the noise variance is
        added to it
    :param centers: model centers, ``[K, d]``
    :param W: the diagonal of the metric ``W`` of eq. (11), ``[d]``
    :param X: queries, ``[N, d]``
    :param weighting: one of ``WEIGHTING_RULES``
    :param top_k: see :func:`mixture_weights`
    :param weighting_variance: one of ``WEIGHTING_VARIANCES``: what the rule weighs each model by
    :param output_scale: ``s``: the models predict ``y / s``; means are multiplied by ``s`` and
        variances by ``s**2`` before they are weighted
    :param output_offset: ``c`` ``[R]``: the models predict ``(y - c) / s``; ``c`` is added to the
        mixture's mean, as to every model's (None: zeros)
    :param fallback: one more model, an expert with no center whose log proximity is
        ``fallback_log_proximity`` at every query
    :param fallback_log_proximity: a finite number, required with ``fallback``
    :param fallback_shares: None, or ``[K]`` numbers in [0, 1] (with ``fallback``): the share of each
        local model's weight handed to the fallback expert (see :func:`shared_weights`)
    :param fallback_offsets: None, or ``[K]`` finite numbers (with ``fallback``): the fallback expert's
        log proximity is raised by ``fallback_offsets[k]`` at queries whose nearest local model is k
    :returns: ``(mean, var)``, each ``[N, R]``
    """
    check_choice(weighting_variance, "weighting_variance", WEIGHTING_VARIANCES)
    log_w = log_proximity(X, centers, W)  # [N, K]
    if log_w.shape[1] != len(models):
        raise ValueError(f"got {len(models)} models for {log_w.shape[1]} centers")
    models = list(models)
    if fallback is None and fallback_shares is not None:
        raise ValueError("fallback_shares are shares of the local models' weights for a fallback expert")
    if fallback is None and fallback_offsets is not None:
        raise ValueError("fallback_offsets are offsets of a fallback expert's log proximity")
    if fallback is not None:
        log_fallback = np.full(log_w.shape[0], _check_log_proximity(fallback_log_proximity))
        if fallback_offsets is not None:
            offsets = check_fallback_offsets(fallback_offsets, len(models))
            log_fallback = fallback_log_proximities(log_w, log_fallback, offsets)
        if fallback_shares is not None:
            fallback_shares = check_fallback_shares(fallback_shares, len(models))
        log_w = np.hstack([log_w, log_fallback[:, None]])
        models.append(fallback)
    predictions = [m.predict(np.asarray(X, dtype=float), include_likelihood=False) for m in models]
    means = output_scale * np.stack([mu for mu, _ in predictions])  # [K, N, R]
    latent = output_scale**2 * np.stack([np.broadcast_to(v, mu.shape) for mu, v in predictions])
    noise = output_scale**2 * np.array([_noise_variance(m) for m in models])  # [K]
    variances = latent + noise[:, None, None]
    weighed = latent if weighting_variance == "latent" else variances
    p = mixture_weights(log_w, weighed.mean(axis=2).T, weighting, top_k=top_k)
    if fallback_shares is not None:
        p = shared_weights(p, fallback_shares)
    mean, var = combine(p, means, variances)
    return (mean if output_offset is None else mean + np.asarray(output_offset, dtype=float)), var


def shared_weights(p, shares):
    """The weights ``p`` [N, K + 1] of K local models and a fallback expert (the last), once each local
    model k has handed the share ``shares[k]`` of its weight to the fallback expert.

    The mixture is then that of each local model's prediction blended with the fallback expert's,
    ``shares[k] N(mu_fallback, v_fallback) + (1 - shares[k]) N(mu_k, v_k)``, weighted by ``p``.
    """
    handed = p[:, :-1] * shares  # [N, K]
    shared = p.copy()
    shared[:, :-1] -= handed
    shared[:, -1] += handed.sum(axis=1)
    return shared


def fallback_log_proximities(log_w, log_proximity, offsets):
    """[N] the fallback expert's log proximity at each query: ``log_proximity`` (a number, or [N]) plus
    ``offsets[k]``, k the local model of largest ``log_w`` [N, K] (the nearest)."""
    return log_proximity + offsets[np.argmax(log_w, axis=1)]


def check_fallback_offsets(offsets, num_models):
    """``offsets`` as ``[num_models]`` floats, which must be finite."""
    offsets = np.array(offsets, dtype=float).reshape(-1)
    if offsets.shape != (num_models,) or not np.all(np.isfinite(offsets)):
        raise ValueError(f"fallback_offsets must be {num_models} finite numbers, got {offsets!r}")
    return offsets


def check_fallback_shares(shares, num_models):
    """``shares`` as ``[num_models]`` floats, which must lie in [0, 1]."""
    shares = np.array(shares, dtype=float).reshape(-1)
    if shares.shape != (num_models,) or not np.all((shares >= 0.0) & (shares <= 1.0)):
        raise ValueError(f"fallback_shares must be {num_models} numbers in [0, 1], got {shares!r}")
    return shares


def _noise_variance(model):
    """The Gaussian noise variance of a GPy model or a :class:`~solar_gp.gp.lazy.LazyOSGPR`."""
    if hasattr(model, "noise_variance"):
        return model.noise_variance
    return model.likelihood.variance.item()


def _check_log_proximity(value):
    """A fallback expert's log proximity as a float, which must be finite."""
    if value is None or not np.isfinite(value):
        raise ValueError(f"fallback_log_proximity must be a finite number, got {value!r}")
    return float(value)


def check_rule(rule, top_k):
    """Validate a weighting rule and its ``top_k``; return the ``top_k`` the rule uses.

    :raises ValueError: for an unknown rule or a ``top_k`` the rule does not take
    """
    if rule not in WEIGHTING_RULES:
        raise ValueError(f"unknown weighting rule {rule!r}; valid rules are {WEIGHTING_RULES}")
    if top_k is not None and (isinstance(top_k, bool) or int(top_k) != top_k or top_k < 1):
        raise ValueError(f"top_k must be a positive integer, got {top_k!r}")
    if rule == "top_k":
        if top_k is None:
            raise ValueError("weighting rule 'top_k' requires top_k")
        return int(top_k)
    if rule == "inverse_variance":
        return PUBLISHED_TOP_K if top_k is None else int(top_k)
    if top_k is not None:
        raise ValueError(f"top_k is used by the rules 'top_k' and 'inverse_variance', not {rule!r}")
    return None


def _weights(log_w, var, rule, top_k):
    """Weights over the last axis of ``log_w`` and ``var`` ``[..., K]``, without validation."""
    if rule == "nearest":
        p = np.zeros_like(log_w)
        np.put_along_axis(p, np.argmax(log_w, axis=-1)[..., None], 1.0, axis=-1)
        return p
    if rule in ("paper", "top_k"):
        score = log_w - var  # log(w_k exp(-V_k)), eq. (17)
    else:
        score = log_w - np.log(var)  # log(w_k / V_k)
    if rule == "top_k":
        score = _restrict(score, log_w, top_k)
    elif rule == "inverse_variance":
        score = _restrict(score, score, top_k)
    score -= score.max(axis=-1, keepdims=True)  # log-sum-exp normalisation
    p = np.exp(score, out=score)
    p /= p.sum(axis=-1, keepdims=True)
    return p


def _restrict(score, key, k):
    """``score`` with the entries outside the ``k`` largest ``key`` of each row set to ``-inf``.

    Entries tied with the k-th largest are kept, so the selection never depends on the order of models.
    """
    num_models = key.shape[-1]
    if k >= num_models:
        return score
    kth = np.partition(key, num_models - k, axis=-1)[..., num_models - k, None]
    return np.where(key >= kth, score, -np.inf)


def _moments(p, means, variances):
    """Mixture moments over the K axis, without validation.

    :param p: ``[..., K]``
    :param means: ``[..., K, R]``
    :param variances: ``[..., K, R]``, or ``[..., K, 1]`` for variances shared by all outputs
    :returns: ``(mean, var)``, each ``[..., R]``
    """
    p = p[..., None, :]  # [..., 1, K]
    mean = p @ means  # [..., 1, R]
    spread = means - mean
    spread *= spread
    spread += variances  # v_k + (mu_k - mean)**2, [..., K, R]
    var = p @ spread
    np.maximum(var, VARIANCE_FLOOR, out=var)
    return mean[..., 0, :], var[..., 0, :]
