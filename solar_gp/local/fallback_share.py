"""How much of each local model's mixture weight the base model (the fallback expert) takes.

A local model fitted to few or noisy pairs can predict its own region worse than the base model,
which has learned every pair. Each local model keeps a uniform sample of its pairs
(:class:`~solar_gp.local.reservoir.PairReservoir`), and on those pairs both it and the base model
predict each pair left out (:mod:`solar_gp.gp.leave_one_out`). For a pair, ``r = log(e_local /
e_base)`` compares their squared leave-one-out errors; model k's share is

    share_k = expit(n_k r_k / 2),   r_k = rbar + lambda_k (mean_k r - rbar),

the probability that the base model predicts the region better, were the errors Gaussian with the
variances ``e``: ``n_k`` is the number of kept pairs, ``mean_k r`` their mean ratio, ``rbar`` the mean
over every kept pair of every model, and ``lambda_k = tau^2 / (tau^2 + sigma^2 / n_k)`` the
empirical-Bayes shrinkage of a random-effects model (``sigma^2`` the mean within-model variance of
``r``, ``tau^2`` the between-model variance of the means beyond what ``sigma^2`` explains). A few noisy
pairs then borrow strength from every region; a region that differs from the rest, by more than its
noise, keeps its own evidence. With fewer than ``MIN_SCORED_MODELS`` scored models the between-model
variance cannot be estimated and every share is zero.

The same evidence also says how much better the local models predict, in general, than the base
model: ``rbar / 2`` is the mean per-pair log likelihood ratio of the base model against them, with
which SolarGP moves the base model's own log proximity in the mixture (``fallback_evidence``). See
docs/choices.md.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

from ..gp.leave_one_out import leave_one_out_squared_error
from .reservoir import PairReservoir

FALLBACK_SHARES = ("pooled", "none")
"""How SolarGP sets the fallback shares: scored as above, or not at all (the mixture rule's weights alone)."""

MIN_SCORED_MODELS = 4
"""Fewest local models with kept pairs for any share to be positive."""

SQUARED_ERROR_FLOOR = 1e-300
"""Squared errors are floored here before their logarithm is taken."""


def log_error_ratios(base, local, reservoir: PairReservoir) -> list[np.ndarray]:
    """Per local model k, ``[n_k]`` the log ratios ``log(e_local / e_base)`` of the squared
    leave-one-out errors at its kept pairs (empty for a model with none).

    :param base: the base model (a :class:`~solar_gp.gp.lazy.LazyOSGPR`).
    :param local: the K local models.
    :param reservoir: their kept pairs, in the units the models learn.
    """
    base_errors = np.empty(0)
    if reservoir.owners.size:
        base_errors = leave_one_out_squared_error(base, reservoir.inputs, reservoir.outputs)
    ratios = []
    for k, model in enumerate(local):
        mine = reservoir.owners == k
        if not mine.any():
            ratios.append(np.empty(0))
            continue
        local_error = leave_one_out_squared_error(model, reservoir.inputs[mine], reservoir.outputs[mine])
        ratios.append(
            np.log(
                np.maximum(local_error, SQUARED_ERROR_FLOOR)
                / np.maximum(base_errors[mine], SQUARED_ERROR_FLOOR)
            )
        )
    return ratios


def mean_log_ratio(ratios: list[np.ndarray], min_models: int = MIN_SCORED_MODELS) -> float | None:
    """``rbar``, the mean log ratio over every kept pair of every model, or None with fewer than
    ``min_models`` models scored.

    :param ratios: per local model, ``[n_k]`` its log ratios (possibly empty).
    """
    scored = [r for r in ratios if r.size]
    if len(scored) < min_models:
        return None
    return float(np.mean(np.concatenate(scored)))


def pooled_shares(ratios: list[np.ndarray], min_models: int = MIN_SCORED_MODELS) -> np.ndarray:
    """``[K]`` the fallback shares of the module docstring from the per-model log error ratios.

    :param ratios: per local model, ``[n_k]`` its log ratios (possibly empty).
    :param min_models: fewest models with ratios for any share to be positive.
    """
    shares = np.zeros(len(ratios))
    scored = [k for k, r in enumerate(ratios) if r.size]
    if len(scored) < min_models:
        return shares
    grand = mean_log_ratio(ratios, min_models)
    sizes = np.array([ratios[k].size for k in scored], dtype=float)
    means = np.array([ratios[k].mean() for k in scored])
    spreads = [ratios[k].var(ddof=1) for k in scored if ratios[k].size > 1]
    within = float(np.mean(spreads)) if spreads else 1.0
    between = max(0.0, float(np.var(means)) - float(np.mean(within / sizes)))
    shrinkage = between / (between + within / sizes) if between > 0.0 else np.zeros_like(sizes)
    estimate = grand + shrinkage * (means - grand)
    shares[scored] = expit(0.5 * sizes * estimate)
    return shares
