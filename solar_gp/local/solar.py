"""``SolarGP``: the local-models manager of SOLAR-GP (Wilcox & Yip 2020, §III).

One base streaming sparse GP over the whole input space supplies the metric ``W = diag(1 /
lengthscale^2)`` (§III-2); K local streaming sparse GPs each learn the pairs of one partition (eq. 11);
prediction is a weighted mixture over the local models (eq. 17). Every model is an :class:`OSGPR`, so
an update costs the same however many pairs came before.
"""

from __future__ import annotations

import copy
import logging
from dataclasses import dataclass

import GPy
import numpy as np

from ..gp import OSGPR
from ..gp.lazy import LazyOSGPR
from ..gp.linalg import single_threaded
from ..metrics import log_density
from ..validation import as_count, as_matrix, as_real, check_choice, matching_rows
from .fallback_share import FALLBACK_SHARES, log_error_ratios, mean_log_ratio, pooled_shares
from .inducing import (
    generation_radius,
    initial_inducing_inputs,
    next_inducing_inputs,
    region_box,
    within_generation_distance,
)
from .mixture import WEIGHTING_RULES, WEIGHTING_VARIANCES, check_rule, mixture_predict
from .partition import CAP_POLICIES, DROPPED, UNOPENED, Partition, log_proximity
from .reservoir import PairReservoir
from .snapshot import PredictorSnapshot

logger = logging.getLogger(__name__)

SEEDING_RULES = ("validated", "restricted", "hyperparameters", "posterior")
"""How a new local model starts (see :class:`SolarGP`)."""

VALIDATED_CANDIDATES = ("restricted", "hyperparameters")
"""The seedings ``"validated"`` chooses between, the first kept on a tie."""

NEW_MODEL_HYPERPARAMETERS = ("base", "learned")
"""What a new local model's first optimisation does with the kernel and noise it starts from."""

NEW_MODEL_NOISE = ("median", "base")
"""The noise variance a new local model starts from (see :func:`new_model_noise_variance`)."""

SOLAR_WEIGHTING_RULES = (*WEIGHTING_RULES, "local_precision")
"""The mixture rules of :mod:`solar_gp.local.mixture`, and ``"local_precision"``, which depends on w_gen."""

BASE_INDUCING_FACTOR = 1
"""The base model's inducing inputs per local model's, by default (see docs/choices.md)."""

BASE_GROWTH = 20
"""The default ``base_growth``: pairs held by the base model alone per inducing input it gains."""

MAX_BASE_INDUCING_FACTOR = 2
"""The default ``max_base_inducing`` as a multiple of ``base_inducing``."""

VALIDATION_PAIRS = 30
"""The default ``validation_pairs``: pairs of each local model its fallback share is scored on."""

LOCAL_PRECISION_SHARPNESS = 2.0
"""The default ``c`` of ``"local_precision"``: weights ``exp(-c d_k^2 / d_gen^2) / V_k`` (see
:class:`SolarGP`, ``weighting_sharpness``; docs/choices.md)."""


@dataclass(frozen=True)
class _State:
    """Everything an update replaces, swapped in one assignment so a failed update changes nothing."""

    base: LazyOSGPR  # the models, built as GPy models only when asked for (docs/training.md)
    local: tuple[LazyOSGPR, ...]
    partition: Partition
    extents: np.ndarray  # [K, 2, d] the smallest and largest input of each local model's pairs
    output_scale: float  # the models learn (Y - output_offset) / output_scale
    output_offset: np.ndarray  # [R]
    num_dropped: int
    num_unassigned: int  # pairs whose new model had too few pairs to open (min_new_pairs)
    rng: np.random.Generator  # advanced by this state's choices of inducing inputs
    reservoir: PairReservoir | None  # the kept pairs of each local model (of (Y - c) / s), if scored
    reservoir_rng: np.random.Generator | None  # advanced by the reservoir's draws
    fallback_shares: np.ndarray | None  # [K] the share of each local model's weight the base takes
    log_ratio: float | None  # rbar, the mean log error ratio of the kept pairs (None: too few scored)


class SolarGP:
    """Sparse Online Locally Adaptive Regression with Gaussian Processes: a streaming regressor.

    Every default below, what it does and what it was chosen on, is in docs/choices.md.

    :param num_inducing: M, inducing inputs per local model.
    :param w_gen: new-model threshold of §III-2: a pair opens a model when max_k w_k < w_gen (eq. 11).
    :param kernel: GPy kernel with a ``lengthscale`` (copied for every model); ``RBF(d, ARD=True)`` by
        default. Its lengthscales in the base model define the metric W.
    :param weighting: mixture rule: ``"local_precision"`` or one of
        :data:`solar_gp.local.mixture.WEIGHTING_RULES`. ``"local_precision"`` is ``"precision"``
        (``w_k / V_k``) with proximity in units of the generation distance ``d_gen``:
        ``p_k ∝ exp(-c d_k^2 / d_gen^2) / V_k`` for a query at W-distance ``d_k`` from center k, that is
        ``w_k^g / V_k`` with ``g = c / (-log w_gen)``, ``c = weighting_sharpness``.
    :param weighting_sharpness: ``c`` of ``"local_precision"`` (not used by the other rules), a
        positive number: how fast a model's weight falls with distance, and (with ``base_fallback``) the
        base model's log proximity ``-c``. A model at the generation distance weighs ``exp(-c)`` times
        one at its center of equal variance.
    :param top_k: models combined by the ``"top_k"`` and ``"inverse_variance"`` rules.
    :param weighting_variance: the variance ``V_k`` the rule weighs each model by: ``"latent"``, of the
        function alone (the noise of the data is the same whichever model predicts), or
        ``"predictive"``, of a new output, noise included (eq. 17 as published). See
        :mod:`solar_gp.local.mixture`.
    :param max_models: cap on the number of local models, None for none. With a cap reached, a pair that
        would open a model goes to the nearest one (``on_cap="nearest"``), or is left out of every local
        model with a logged warning and counted in :attr:`num_dropped` (``on_cap="drop"``, the published
        code's behaviour, which it did silently); the base model learns it either way.
    :param on_cap: ``"nearest"`` or ``"drop"``, see ``max_models``.
    :param base_inducing: inducing inputs of the base model; ``BASE_INDUCING_FACTOR * num_inducing`` by
        default.
    :param base_growth: the base model gains one inducing input for every ``base_growth`` pairs that no
        local model holds (too few of an update's pairs to open a model, or dropped at ``max_models``),
        up to ``max_base_inducing``: those pairs are the base model's alone to fit. A positive number,
        or None for a base model of ``base_inducing`` always (the paper). See docs/choices.md.
    :param max_base_inducing: the most inducing inputs the base model grows to under ``base_growth``;
        None: ``MAX_BASE_INDUCING_FACTOR * base_inducing``.
    :param new_model_seeding: how a new local model starts (§III-3 "seed it with the current base
        model"); it always takes the base model's kernel and noise hyperparameters, and its inducing
        inputs are its first pairs, filled up to M with base inducing inputs nearest to them.
        ``"posterior"`` (the authors' code): its streaming prior is the base model's whole posterior;
        ``"restricted"``: the exact marginal of the base posterior on the base inducing inputs within
        ``d_gen`` of its pairs (the M nearest if there are none), see
        :meth:`~solar_gp.gp.StreamingPrior.marginal`; ``"hyperparameters"``: no prior, a first-batch
        bound on its own pairs; ``"validated"``: one of the ``VALIDATED_CANDIDATES``, chosen on held-out
        pairs: a candidate of each, trained on the first half of the new model's pairs (in the order
        given), predicts the second half, and the seeding whose candidate gives it the higher log
        predictive density makes the model from all its pairs (see :func:`held_out_log_density`;
        ``"restricted"`` for a model of one pair).
    :param inducing_refresh: fraction of an updated model's inducing inputs replaced by new pairs
        before optimisation ("incorporating new data as part of the initial support points can help
        bias towards newer data", §III-3), rounded to a whole number of rows; 0 keeps the previous
        inducing inputs (the paper's "typically"). A model with fewer than M inducing inputs always
        grows towards M from its new pairs.
    :param inducing_region: keep each local model's inducing inputs in its region: the box around the
        pairs it has received widened by the generation distance (see :mod:`solar_gp.local.inducing`),
        bounded there while optimised, and fill a new model's inducing inputs only from that box.
    :param new_model_hyperparameters: ``"base"``: a new local model keeps the base model's kernel and
        noise hyperparameters in its first optimisation (its inducing inputs are optimised), and learns
        its own from its second batch on; ``"learned"`` (the paper): it optimises them on its first pairs.
    :param new_model_noise: the noise variance a new local model starts from: ``"median"``, the median
        over the base model and every local model given at least M pairs (:func:`new_model_noise_variance`);
        ``"base"`` (the paper's seeding), the base model's.
    :param restricted_radius: under ``"restricted"`` seeding (and for that candidate of
        ``"validated"``), the W-distance (in base lengthscales) from its pairs within which the base
        inducing inputs make a new model's prior and fill its inducing inputs; None: the generation
        distance ``d_gen``. Wider suits streams whose base model fits the domain, at a cost on
        workspace tours (docs/choices.md).
    :param share_radius: None, or a positive number ``r`` (``inf``: every pair): every existing local
        model also learns the pairs of an update within ``r d_gen`` of its center (W-distance), besides
        those assigned to it, as a receptive field learns every input that activates it: pairs assigned
        to other models and pairs whose new model was too small to open (``min_new_pairs``), not pairs
        dropped at a cap (``on_cap="drop"``). Its center and pair count follow its assigned pairs only.
        None: each pair goes to one local model at most (the paper's partition). No effect at w_gen 0
        or 1. See docs/choices.md.
    :param min_new_pairs: fewest pairs of one update a new local model must receive to be opened; the
        pairs of a model too small to open are learned by the base model only, and by the local models
        within ``share_radius`` when it is set (a later update may open a model there). None: one more
        than a model's kernel and noise hyperparameters (d + 3 for an ARD RBF kernel); 1 opens a model
        for any pair (the paper).
    :param scale_outputs: learn ``Y / s``, ``s`` the root mean square of the initial outputs, and
        predict in the units of ``Y``: the fit is then the same at any output scale.
    :param center_outputs: learn ``(Y - c) / s``, ``c`` [R] the mean of the initial outputs, and ``s``
        (under ``scale_outputs``) the root mean square of the centered initial outputs; predictions add
        ``c`` back. For outputs with a large constant part; off by default (docs/choices.md).
    :param base_collapse_guard: when an update's optimisation leaves the base model explaining its
        outputs as noise (a signal variance below its noise variance) where before the update it did
        not, redo that update with the base's kernel and noise held (its inducing inputs still
        optimised). The base's lengthscales are the metric of the partition and the mixture, and a base
        fitted to noise moves them far from where the local models were placed. False: every optimum
        is kept (the paper). See docs/choices.md.
    :param base_fallback: also weigh the base model in the mixture, as an expert whose proximity at
        every query is that of a point at ``fallback_distance`` times the generation distance ``d_gen``
        (at 1, ``w_gen``: the proximity of a pair that just opens a model).
    :param fallback_distance: see ``base_fallback``; a positive number.
    :param fallback_share: under ``base_fallback``, how much of each local model's mixture weight the
        base model takes: ``"pooled"``, the probability that the base model predicts the local model's
        pairs better, scored after every update on a uniform sample of ``validation_pairs`` of them,
        each left out, and pooled across the local models (see :mod:`solar_gp.local.fallback_share`);
        zero for all until ``MIN_SCORED_MODELS`` models have pairs kept. ``"none"``: the weights of the
        mixture rule alone.
    :param validation_pairs: the most pairs of each local model kept to score its fallback share.
    :param fallback_evidence: under ``fallback_share="pooled"``, also raise the base model's log proximity
        by ``rbar / 2``, the mean per-pair log likelihood ratio of the base model against the local
        models over every kept pair (lowered where the local models predict better), at queries whose
        nearest local model holds at least M pairs; from ``MIN_SCORED_MODELS`` scored models on.
    :param max_iters: optimiser iterations for each model at each update.
    :param noise_variance: initial Gaussian noise variance of the first model (of ``Y / s`` under
        ``scale_outputs``).
    :param seed: seed of the random choices of inducing inputs.
    """

    def __init__(
        self,
        num_inducing: int = 25,
        w_gen: float = 0.98,
        *,
        kernel=None,
        weighting: str = "local_precision",
        weighting_sharpness: float = LOCAL_PRECISION_SHARPNESS,
        top_k: int | None = None,
        weighting_variance: str = "latent",
        max_models: int | None = None,
        on_cap: str = "nearest",
        base_inducing: int | None = None,
        base_growth: float | None = BASE_GROWTH,
        max_base_inducing: int | None = None,
        new_model_seeding: str = "validated",
        inducing_refresh: float = 0.1,
        inducing_region: bool = False,
        new_model_hyperparameters: str = "base",
        new_model_noise: str = "median",
        restricted_radius: float | None = None,
        share_radius: float | None = None,
        min_new_pairs: int | None = None,
        scale_outputs: bool = True,
        center_outputs: bool = False,
        base_collapse_guard: bool = True,
        base_fallback: bool = True,
        fallback_distance: float = 1.0,
        fallback_share: str = "pooled",
        validation_pairs: int = VALIDATION_PAIRS,
        fallback_evidence: bool = True,
        max_iters: int = 10,
        noise_variance: float = 1e-2,
        seed: int | None = None,
    ):
        for name, radius in (("restricted_radius", restricted_radius), ("share_radius", share_radius)):
            if radius is not None and not as_real(radius, name) > 0:
                raise ValueError(f"{name} must be positive or None, got {radius!r}")
        w_gen, weighting_sharpness, inducing_refresh, noise_variance, fallback_distance = (
            as_real(value, name)
            for value, name in (
                (w_gen, "w_gen"),
                (weighting_sharpness, "weighting_sharpness"),
                (inducing_refresh, "inducing_refresh"),
                (noise_variance, "noise_variance"),
                (fallback_distance, "fallback_distance"),
            )
        )
        as_count(num_inducing, "num_inducing")
        if base_inducing is None:
            base_inducing = BASE_INDUCING_FACTOR * as_count(num_inducing, "num_inducing")
        as_count(base_inducing, "base_inducing")
        if base_growth is not None and not as_real(base_growth, "base_growth") > 0:
            raise ValueError(f"base_growth must be positive or None, got {base_growth!r}")
        if max_base_inducing is not None and as_count(max_base_inducing, "max_base_inducing") < base_inducing:
            raise ValueError(
                f"max_base_inducing must be at least base_inducing ({base_inducing}), "
                f"got {max_base_inducing!r}"
            )
        if not 0.0 <= w_gen <= 1.0:
            raise ValueError(f"w_gen must be in [0, 1], got {w_gen!r}")
        if weighting == "local_precision":
            check_rule("precision", top_k)
        elif weighting in WEIGHTING_RULES:
            check_rule(weighting, top_k)
        else:
            raise ValueError(f"unknown weighting rule {weighting!r}; valid rules are {SOLAR_WEIGHTING_RULES}")
        if not 0.0 < weighting_sharpness < np.inf:
            raise ValueError(f"weighting_sharpness must be positive and finite, got {weighting_sharpness!r}")
        check_choice(weighting_variance, "weighting_variance", WEIGHTING_VARIANCES)
        if max_models is not None:
            as_count(max_models, "max_models")
        check_choice(on_cap, "on_cap", CAP_POLICIES)
        check_choice(new_model_seeding, "new_model_seeding", SEEDING_RULES)
        if not 0.0 <= inducing_refresh <= 1.0:
            raise ValueError(f"inducing_refresh must be in [0, 1], got {inducing_refresh!r}")
        check_choice(new_model_hyperparameters, "new_model_hyperparameters", NEW_MODEL_HYPERPARAMETERS)
        check_choice(new_model_noise, "new_model_noise", NEW_MODEL_NOISE)
        if min_new_pairs is not None:
            as_count(min_new_pairs, "min_new_pairs")
        if not fallback_distance > 0:
            raise ValueError(f"fallback_distance must be positive, got {fallback_distance!r}")
        check_choice(fallback_share, "fallback_share", FALLBACK_SHARES)
        as_count(validation_pairs, "validation_pairs")
        for name, flag in (
            ("inducing_region", inducing_region),
            ("scale_outputs", scale_outputs),
            ("center_outputs", center_outputs),
            ("base_collapse_guard", base_collapse_guard),
            ("base_fallback", base_fallback),
            ("fallback_evidence", fallback_evidence),
        ):
            if not isinstance(flag, bool | np.bool_):
                raise ValueError(f"{name} must be True or False, got {flag!r}")
        as_count(max_iters, "max_iters", minimum=0)
        if not noise_variance > 0:
            raise ValueError(f"noise_variance must be positive, got {noise_variance!r}")
        if kernel is not None:
            _metric(kernel)
        self.num_inducing = int(num_inducing)
        self.base_inducing = int(base_inducing)
        self.base_growth = None if base_growth is None else float(base_growth)
        self.max_base_inducing = None if max_base_inducing is None else int(max_base_inducing)
        self.w_gen = float(w_gen)
        self.kernel = kernel
        self.weighting = weighting
        self.weighting_sharpness = float(weighting_sharpness)
        self.top_k = top_k
        self.weighting_variance = weighting_variance
        self.max_models = max_models
        self.on_cap = on_cap
        self.new_model_seeding = new_model_seeding
        self.inducing_refresh = float(inducing_refresh)
        self.inducing_region = bool(inducing_region)
        self.new_model_hyperparameters = new_model_hyperparameters
        self.new_model_noise = new_model_noise
        self.restricted_radius = None if restricted_radius is None else float(restricted_radius)
        self.share_radius = None if share_radius is None else float(share_radius)
        self.min_new_pairs = None if min_new_pairs is None else int(min_new_pairs)
        self.scale_outputs = bool(scale_outputs)
        self.center_outputs = bool(center_outputs)
        self.base_collapse_guard = bool(base_collapse_guard)
        self.base_fallback = bool(base_fallback)
        self.fallback_distance = float(fallback_distance)
        self.fallback_share = fallback_share
        self.validation_pairs = int(validation_pairs)
        self.fallback_evidence = bool(fallback_evidence)
        self.max_iters = int(max_iters)
        self.noise_variance = float(noise_variance)
        self.seed = seed
        self._state: _State | None = None

    # ------------------------------------------------------------------ learning

    @single_threaded
    def initialize(self, X, Y, *, reset: bool = False) -> None:
        """Train the first sparse GP on the initial pairs (§III-1): it seeds the base and first local model.

        :param X: [N, d] initial inputs (e.g. end-effector positions of jittered joints).
        :param Y: [N, R] initial outputs.
        :param reset: allow re-initialising a trained model, which discards everything it learned.
        :raises ValueError: if the model is already initialised and ``reset`` is False.
        """
        if self.is_initialized and not reset:
            raise ValueError("the model is already initialised: pass reset=True to discard what it learned")
        X = as_matrix(X, "X")
        Y = as_matrix(Y, "Y")
        matching_rows(X, Y)
        kernel = self.kernel.copy() if self.kernel is not None else GPy.kern.RBF(X.shape[1], ARD=True)
        if kernel.input_dim != X.shape[1]:
            raise ValueError(f"kernel has input_dim {kernel.input_dim} but X has {X.shape[1]} columns")
        output_offset = Y.mean(axis=0) if self.center_outputs else np.zeros(Y.shape[1])
        Y = Y - output_offset
        output_scale = _root_mean_square(Y) if self.scale_outputs else 1.0
        Y = Y / output_scale
        likelihood = GPy.likelihoods.Gaussian(variance=self.noise_variance)
        rng = np.random.default_rng(self.seed)
        first = self._optimized(
            LazyOSGPR(
                OSGPR(
                    X,
                    Y,
                    kernel,
                    initial_inducing_inputs(X, self.num_inducing, rng),
                    likelihood=likelihood,
                    name="local_0",
                )
            )
        )
        base = (
            LazyOSGPR(first.model.copy())
            if self.base_inducing == self.num_inducing
            else self._optimized(
                first.successor(X, Y, initial_inducing_inputs(X, self.base_inducing, rng), prior=None)
            )
        )
        base.name = "base"
        reservoir = reservoir_rng = None
        if self._scores_fallback_shares:
            reservoir_rng = rng.spawn(1)[0]
            reservoir = PairReservoir.empty(X.shape[1], Y.shape[1], self.validation_pairs)
            reservoir = reservoir.offered(X, Y, 0, reservoir_rng)
        shares, log_ratio = _scored(base, (first,), reservoir)
        self._state = _State(
            base=base,
            local=(first,),
            partition=Partition(centers=X.mean(axis=0, keepdims=True), counts=[X.shape[0]]),
            extents=np.stack([X.min(axis=0), X.max(axis=0)])[None],
            output_scale=output_scale,
            output_offset=output_offset,
            num_dropped=0,
            num_unassigned=0,
            rng=rng,
            reservoir=reservoir,
            reservoir_rng=reservoir_rng,
            fallback_shares=shares,
            log_ratio=log_ratio,
        )
        logger.info(
            "initialised on %d pairs: M=%d, base M=%d", X.shape[0], self.num_inducing, self.base_inducing
        )

    @single_threaded
    def update(self, X, Y) -> None:
        """Learn a batch of new pairs (§III-2, §III-3).

        The base model is updated and optimised with every pair, its inducing inputs grown under
        ``base_growth`` (under ``base_collapse_guard`` again, its kernel and noise held, if the optimum
        explains the outputs as noise) and W refreshed from
        it; each pair then goes to its nearest local model or opens a new one (eq. 11), and under
        ``share_radius`` also to every existing local model whose center is that near; every local
        model that received pairs is updated from its own previous state (a new one from the base
        model) and optimised, and under ``fallback_share="pooled"`` the fallback shares are scored
        again. If anything fails, the exception propagates and the model is exactly as
        before.

        :param X: [N, d] new inputs.
        :param Y: [N, R] new outputs.
        """
        state = self._require_state()
        X = as_matrix(X, "X", columns=self.input_dim)
        Y = as_matrix(Y, "Y", columns=self.output_dim)
        matching_rows(X, Y)
        Y = (Y - state.output_offset) / state.output_scale
        rng = copy.deepcopy(state.rng)
        reservoir, reservoir_rng = self._reservoir_to_update(state)
        base = self._updated_base(state.base, X, Y, rng, self._base_inducing_target(state))
        W = _model_metric(base)
        labels, partition = state.partition.assign(
            X,
            W,
            self.w_gen,
            max_models=self.max_models,
            on_cap=self.on_cap,
            min_new_inputs=self._min_new_pairs(base),
        )
        local = list(state.local)
        extents = np.concatenate(
            [state.extents, np.zeros((partition.num_models - len(local), *state.extents.shape[1:]))]
        )
        shared = self._shared_pairs(X, labels, partition.centers[: len(state.local)], W)
        for k in range(partition.num_models):
            receives = labels == k
            if shared is not None and k < len(state.local):
                receives |= shared[:, k]
            if not receives.any():
                continue
            Xk, Yk = X[receives], Y[receives]
            is_new = k >= len(state.local)
            extents[k] = _grown_extent(None if is_new else extents[k], Xk)
            region = self._region(extents[k], W)
            if is_new:
                noise = self._new_model_noise(base, local, partition.counts)
                model = self._new_local(base, W, Xk, Yk, region, rng, noise_variance=noise)
                model.name = f"local_{k}"
            else:
                model = local[k].update(
                    Xk,
                    Yk,
                    Z=next_inducing_inputs(local[k].Z, Xk, self.num_inducing, self.inducing_refresh, rng),
                )
            model = self._optimized(
                model,
                hyperparameters=not is_new or self.new_model_hyperparameters == "learned",
                region=region,
            )
            if is_new:
                local.append(model)
            else:
                local[k] = model
            if reservoir is not None:
                reservoir = reservoir.offered(Xk, Yk, k, reservoir_rng)
        num_new = len(local) - len(state.local)
        if num_new:
            logger.info("opened %d new local model(s): %d in all", num_new, len(local))
        shares, log_ratio = _scored(base, local, reservoir)
        self._state = _State(
            base=base,
            local=tuple(local),
            partition=partition,
            extents=extents,
            output_scale=state.output_scale,
            output_offset=state.output_offset,
            num_dropped=state.num_dropped + int(np.sum(labels == DROPPED)),
            num_unassigned=state.num_unassigned + int(np.sum(labels == UNOPENED)),
            rng=rng,
            reservoir=reservoir,
            reservoir_rng=reservoir_rng,
            fallback_shares=shares,
            log_ratio=log_ratio,
        )

    @property
    def _scores_fallback_shares(self) -> bool:
        """Whether the fallback shares are scored: ``fallback_share="pooled"`` with a fallback expert."""
        return self.fallback_share == "pooled" and self.base_fallback and self.w_gen > 0.0

    def _reservoir_to_update(self, state: _State) -> tuple[PairReservoir | None, np.random.Generator | None]:
        """The kept pairs an update goes on from, and a copy of their generator: none unless the shares
        are scored; none kept yet for a model whose shares were not scored before (a setting changed, or a
        file saved before the shares existed)."""
        if not self._scores_fallback_shares:
            return None, None
        if state.reservoir is None:
            reservoir = PairReservoir.empty(
                self.input_dim, self.output_dim, self.validation_pairs, num_models=len(state.local)
            )
            return reservoir, copy.deepcopy(state.rng).spawn(1)[0]
        return state.reservoir, copy.deepcopy(state.reservoir_rng)

    def _base_inducing_target(self, state: _State) -> int:
        """The inducing count the base model's next update grows towards: ``base_inducing``, plus one for
        every ``base_growth`` pairs no local model holds, at most ``max_base_inducing``."""
        if self.base_growth is None:
            return self.base_inducing
        most = self.max_base_inducing
        if most is None:
            most = MAX_BASE_INDUCING_FACTOR * self.base_inducing
        alone = state.num_unassigned + state.num_dropped
        return min(most, self.base_inducing + int(alone // self.base_growth))

    def _updated_base(
        self, base: LazyOSGPR, X: np.ndarray, Y: np.ndarray, rng, num_inducing: int
    ) -> LazyOSGPR:
        """The base model updated with the batch (X, Y) and optimised, its inducing inputs grown towards
        ``num_inducing``; under ``base_collapse_guard`` again with its kernel and noise held if the
        optimum explains the outputs as noise."""
        Z = next_inducing_inputs(base.Z, X, num_inducing, self.inducing_refresh, rng)
        updated = self._optimized(base.update(X, Y, Z=Z))
        if not (self.base_collapse_guard and collapsed_to_noise(base, updated)):
            return updated
        logger.info(
            "the base model's optimum explains its outputs as noise (signal / noise variance %.3g, "
            "%.3g before the update): this update holds its kernel and noise",
            updated.signal_variance / updated.noise_variance,
            base.signal_variance / base.noise_variance,
        )
        return self._optimized(base.update(X, Y, Z=Z), hyperparameters=False)

    def _shared_pairs(
        self, X: np.ndarray, labels: np.ndarray, centers: np.ndarray, W: np.ndarray
    ) -> np.ndarray | None:
        """[N, K] whether each of the pairs X [N, d] (``labels`` [N] from the partition) is shared with
        each of the K existing models of ``centers`` [K, d]: within ``share_radius`` generation
        distances of its center and not dropped at a cap. None when no pair is shared."""
        if self.share_radius is None or not 0.0 < self.w_gen < 1.0 or centers.shape[0] == 0:
            return None
        near = log_proximity(X, centers, W) >= self.share_radius**2 * np.log(self.w_gen)
        return near & (labels != DROPPED)[:, None]

    def _new_model_noise(self, base: LazyOSGPR, local, counts: np.ndarray) -> float | None:
        """The noise variance a new local model starts from under ``new_model_noise`` (None: the base's)."""
        if self.new_model_noise == "base":
            return None
        informed = [model.noise_variance for model, count in zip(local, counts) if count >= self.num_inducing]
        return new_model_noise_variance(base.noise_variance, informed)

    def _new_local(
        self,
        base: LazyOSGPR,
        W: np.ndarray,
        X,
        Y,
        region: tuple[np.ndarray, np.ndarray] | None,
        rng,
        *,
        noise_variance: float | None = None,
    ) -> LazyOSGPR:
        """A new local model for its first pairs (X, Y), seeded by ``new_model_seeding`` (§III-3), not
        yet optimised (see :meth:`_seeded_local`; ``"validated"`` trains a candidate of each
        of its seedings first, :meth:`_validated_seeding`)."""
        seeding = self.new_model_seeding
        if seeding == "validated":
            seeding = self._validated_seeding(base, W, X, Y, region, rng, noise_variance)
        return self._seeded_local(seeding, base, W, X, Y, region, rng, noise_variance)

    def _validated_seeding(self, base, W, X, Y, region, rng, noise_variance) -> str:
        """The one of ``VALIDATED_CANDIDATES`` whose candidate, made and trained on the first half of
        the pairs (X, Y) as the model would be, predicts the second half with the higher log density.

        The candidates draw from copies of ``rng``, so the model made after them is the one its seeding
        alone makes. A candidate whose bound cannot be evaluated (a matrix not positive definite)
        loses (a warning says so); if every one does, the first is returned, and the model's own
        training raises if its bound cannot be evaluated either.
        """
        fit = X.shape[0] // 2
        if fit == 0:
            return VALIDATED_CANDIDATES[0]
        scores = []
        for seeding in VALIDATED_CANDIDATES:
            candidate = self._seeded_local(
                seeding, base, W, X[:fit], Y[:fit], region, copy.deepcopy(rng), noise_variance
            )
            try:
                self._optimized(
                    candidate, hyperparameters=self.new_model_hyperparameters == "learned", region=region
                )
            except np.linalg.LinAlgError as error:
                logger.warning(
                    "validated seeding: the %r candidate could not be trained (%s)", seeding, error
                )
                scores.append(-np.inf)
                continue
            scores.append(held_out_log_density(candidate, X[fit:], Y[fit:]))
        chosen = VALIDATED_CANDIDATES[int(np.argmax(scores))]
        logger.debug("validated seeding chose %r (held-out log densities %s)", chosen, scores)
        return chosen

    def _seeded_local(self, seeding: str, base: LazyOSGPR, W, X, Y, region, rng, noise_variance) -> LazyOSGPR:
        """A new local model for the pairs (X, Y) under one of the plain seedings, not yet optimised.

        Its inducing inputs are up to M of its pairs, then (when seeded with a prior) base inducing
        inputs nearest to the pairs' mean, those of the prior only under ``"restricted"`` and those in
        the model's ``region`` only (a box ``(low, high)``) when one is given. It takes the base model's
        kernel, and its noise variance unless ``noise_variance`` is given.
        """
        Z = initial_inducing_inputs(X, self.num_inducing, rng)
        if seeding == "hyperparameters":
            return base.successor(X, Y, Z, prior=None, noise_variance=noise_variance)
        Zb = base.Z
        candidates = np.argsort(np.sum((Zb - X.mean(axis=0)) ** 2, axis=1))
        prior = base.streaming_prior()
        if seeding == "restricted":
            near = within_generation_distance(Zb[candidates], X, W, self._restriction_threshold())
            kept = candidates[near] if np.any(near) else candidates[: self.num_inducing]
            prior = prior.marginal(kept)
            candidates = kept
        if region is not None:
            candidates = candidates[
                np.all((Zb[candidates] >= region[0]) & (Zb[candidates] <= region[1]), axis=1)
            ]
        Z = np.vstack([Z, Zb[candidates[: self.num_inducing - Z.shape[0]]]])
        return base.successor(X, Y, Z, prior=prior, noise_variance=noise_variance)

    def _restriction_threshold(self) -> float:
        """The proximity (eq. 11) within which base inducing inputs restrict a new model's prior:
        ``w_gen``, or that of a point at ``restricted_radius``."""
        if self.restricted_radius is None:
            return self.w_gen
        return float(np.exp(-0.5 * self.restricted_radius**2))

    def _region(self, extent: np.ndarray, W: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The box ``(low, high)`` a local model's inducing inputs stay in, or None (``inducing_region``)."""
        if not self.inducing_region or not 0.0 < self.w_gen < 1.0:
            return None
        return region_box(extent, generation_radius(W, self.w_gen))

    def _min_new_pairs(self, model: LazyOSGPR) -> int:
        """``min_new_pairs``, or (None) one more than ``model``'s kernel and noise hyperparameters."""
        if self.min_new_pairs is not None:
            return self.min_new_pairs
        return model.num_hyperparameters + 1

    def _optimized(
        self,
        model: LazyOSGPR,
        *,
        hyperparameters: bool = True,
        region: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> LazyOSGPR:
        """``model`` trained for ``max_iters``; unless ``hyperparameters``, its kernel and noise are held
        (see :meth:`~solar_gp.gp.lazy.LazyOSGPR.train`); with a ``region`` (a box ``(low, high)``), its
        inducing inputs are bounded to it first."""
        if region is not None:
            model.bound_inducing_inputs(*region)
        model.train(self.max_iters, hold=not hyperparameters)
        return model

    # ------------------------------------------------------------------ prediction

    def predict(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Mixture prediction over the local models, weighted by the ``weighting`` rule.

        :param X: [N, d] queries.
        :returns: ``(mean, var)``, each [N, R]; ``var`` is the variance of the mixture, noise included.
        """
        state = self._require_state()
        X = as_matrix(X, "X", columns=self.input_dim)
        models, centers, metric = self._mixture_models(state)
        return mixture_predict(models, centers, metric, X, **self._mixture_options(state))

    def predict_base(self, X) -> tuple[np.ndarray, np.ndarray]:
        """The base model's prediction alone, in the units of Y (its own ``predict`` gives ``(Y - c) / s``).

        :param X: [N, d] queries.
        :returns: ``(mean, var)``, each [N, R]; ``var`` includes the noise variance.
        """
        state = self._require_state()
        X = as_matrix(X, "X", columns=self.input_dim)
        mean, var = state.base.predict(X)
        return (
            state.output_scale * mean + state.output_offset,
            state.output_scale**2 * np.broadcast_to(var, mean.shape),
        )

    def snapshot(self) -> PredictorSnapshot:
        """A frozen, picklable numpy predictor equal to :meth:`predict` (see :class:`PredictorSnapshot`)."""
        state = self._require_state()
        return PredictorSnapshot.from_models(*self._mixture_models(state), **self._mixture_options(state))

    def _mixture_models(self, state: _State) -> tuple[tuple[LazyOSGPR, ...], np.ndarray, np.ndarray]:
        """The local models, their centers and the metric ``gain W`` the mixture weighs them with."""
        _, gain = self._mixture_rule()
        return state.local, state.partition.centers, gain * self.W

    def _mixture_options(self, state: _State) -> dict:
        """The keyword arguments of the mixture: rule, ``top_k``, output scale, and the fallback expert.

        Under ``base_fallback`` the base model's log proximity is that of a point at ``fallback_distance``
        times the generation distance under the mixture's metric ``gain W``: ``rho^2 gain log w_gen``
        (``-c rho^2`` under ``"local_precision"``, ``rho = fallback_distance``), and it takes the
        fallback shares of the local models' weights when they are scored; under ``fallback_evidence``
        its log proximity moves by ``rbar / 2`` where the nearest local model holds at least M pairs.
        """
        rule, gain = self._mixture_rule()
        options = {
            "weighting": rule,
            "top_k": self.top_k,
            "weighting_variance": self.weighting_variance,
            "output_scale": state.output_scale,
            "output_offset": state.output_offset,
        }
        if self.base_fallback and self.w_gen > 0.0:
            options.update(
                fallback=state.base,
                fallback_log_proximity=self.fallback_distance**2 * gain * np.log(self.w_gen),
            )
            if self._scores_fallback_shares and state.fallback_shares is not None:
                options["fallback_shares"] = state.fallback_shares
                if self.fallback_evidence and state.log_ratio is not None:
                    informed = state.partition.counts >= self.num_inducing
                    options["fallback_offsets"] = 0.5 * state.log_ratio * informed
        return options

    def _mixture_rule(self) -> tuple[str, float]:
        """The rule of :mod:`~solar_gp.local.mixture` and the gain: the mixture weighs with ``gain W``."""
        return mixture_rule(self.weighting, self.w_gen, self.weighting_sharpness)

    # ------------------------------------------------------------------ state

    def save(self, file) -> None:
        """Write the settings and the learned state to ``file``, a path or a binary file object.

        A loaded model predicts exactly as this one and, given the same data, updates to the same
        model (see docs/file-format.md).
        """
        from ..persistence import save

        save(self, file)

    @classmethod
    def load(cls, file) -> SolarGP:
        """The model saved in ``file`` (a path or a binary file object) by :meth:`save`.

        :raises ValueError: naming the file, if it is truncated, corrupted, of another format version
            or kind, or altered.
        """
        from ..persistence import load

        return load(file, cls)

    def _require_state(self) -> _State:
        if self._state is None:
            raise RuntimeError("SolarGP is not initialised: call initialize(X, Y) first")
        return self._state

    @property
    def is_initialized(self) -> bool:
        """Whether :meth:`initialize` has run."""
        return self._state is not None

    @property
    def base_model(self) -> OSGPR:
        """The base model: one streaming sparse GP over all pairs (of ``(Y - c) / s``), the source of W."""
        return self._require_state().base.model

    @property
    def local_models(self) -> tuple[OSGPR, ...]:
        """The K local models (of ``(Y - c) / s``, see ``scale_outputs`` and ``center_outputs``)."""
        return tuple(model.model for model in self._require_state().local)

    @property
    def num_models(self) -> int:
        """K, the number of local models."""
        return len(self._require_state().local)

    @property
    def centers(self) -> np.ndarray:
        """[K, d] centers of the local models: running means of their pairs."""
        return self._require_state().partition.centers

    @property
    def pair_counts(self) -> np.ndarray:
        """[K] the number of pairs each local model has received."""
        return self._require_state().partition.counts

    @property
    def output_scale(self) -> float:
        """``s``: the models learn ``(Y - c) / s`` (1 unless ``scale_outputs``)."""
        return self._require_state().output_scale

    @property
    def output_offset(self) -> np.ndarray:
        """``c`` [R]: the models learn ``(Y - c) / s`` (zeros unless ``center_outputs``)."""
        return self._require_state().output_offset.copy()

    @property
    def fallback_shares(self) -> np.ndarray:
        """[K] the share of each local model's mixture weight the base model takes (see
        ``fallback_share``; zeros when the shares are not scored)."""
        shares = self._require_state().fallback_shares
        return np.zeros(self.num_models) if shares is None else shares.copy()

    @property
    def num_dropped(self) -> int:
        """Pairs left out of every local model under ``on_cap="drop"``."""
        return self._require_state().num_dropped

    @property
    def num_unassigned(self) -> int:
        """Pairs only the base model learned: their new local model had fewer than ``min_new_pairs``.

        With :attr:`num_dropped`, the pairs learned that :attr:`pair_counts` does not count.
        """
        return self._require_state().num_unassigned

    @property
    def W(self) -> np.ndarray:
        """[d] the diagonal of the metric of eq. (11), 1 / lengthscale^2 of the base model."""
        return _model_metric(self._require_state().base)

    @property
    def input_dim(self) -> int:
        """d."""
        return self._require_state().base.input_dim

    @property
    def output_dim(self) -> int:
        """R."""
        return self._require_state().base.output_dim

    def __repr__(self) -> str:
        settings = (
            f"num_inducing={self.num_inducing}, w_gen={self.w_gen}, weighting={self.weighting!r}, "
            f"new_model_seeding={self.new_model_seeding!r}, max_iters={self.max_iters}"
        )
        if self._state is None:
            return f"{type(self).__name__}({settings}; not initialised)"
        return (
            f"{type(self).__name__}({settings}; {self.num_models} local model(s) of "
            f"{self.pair_counts.tolist()} pairs, a base model of {self._state.base.Z.shape[0]} inducing "
            f"inputs, d={self.input_dim}, R={self.output_dim})"
        )


def mixture_rule(
    weighting: str, w_gen: float, sharpness: float = LOCAL_PRECISION_SHARPNESS
) -> tuple[str, float]:
    """The rule of :mod:`~solar_gp.local.mixture` that a SolarGP ``weighting`` means, and the gain:
    the mixture weighs with the metric ``gain W``.

    ``"local_precision"`` is ``"precision"`` under the metric ``g W``: ``w_k^g`` is the proximity
    of eq. (11) under ``g W``. Its limits: at w_gen 1 (``g`` infinite) the nearest model alone; at
    w_gen 0 no second model ever opens, and plain precision weighting is as good as any. Every other
    rule keeps W (gain 1).

    :param weighting: one of :data:`SOLAR_WEIGHTING_RULES`.
    :param w_gen: the new-model threshold.
    :param sharpness: ``c`` of ``"local_precision"`` (``weighting_sharpness`` of :class:`SolarGP`).
    """
    if weighting != "local_precision":
        return weighting, 1.0
    if w_gen >= 1.0:
        return "nearest", 1.0
    if w_gen <= 0.0:
        return "precision", 1.0
    return "precision", sharpness / -np.log(w_gen)


def collapsed_to_noise(before: LazyOSGPR, after: LazyOSGPR) -> bool:
    """Whether ``after`` explains its outputs as noise (its signal variance below its noise variance)
    where ``before``, the model it was updated from, did not."""
    return after.signal_variance < after.noise_variance and before.signal_variance >= before.noise_variance


def held_out_log_density(model: LazyOSGPR, X: np.ndarray, Y: np.ndarray) -> float:
    """``sum log N(y; mean, var)`` over the pairs (X [N, d], Y [N, R]) and outputs, under ``model``'s
    predictive density (noise included): how well a candidate new model predicts pairs it did not see.
    """
    mean, var = model.predict(X)
    return float(np.sum(log_density(Y, mean, var)))


def _scored(base, local, reservoir) -> tuple[np.ndarray | None, float | None]:
    """The fallback shares ``[K]`` and ``rbar`` of the local models' kept pairs; ``(None, None)`` for no
    reservoir (the shares not scored)."""
    if reservoir is None:
        return None, None
    ratios = log_error_ratios(base, local, reservoir)
    return pooled_shares(ratios), mean_log_ratio(ratios)


def _root_mean_square(Y: np.ndarray) -> float:
    """The root mean square of all entries of Y, or 1 for all-zero outputs: the scale of ``scale_outputs``."""
    scale = float(np.sqrt(np.mean(Y * Y)))
    return scale if scale > 0.0 else 1.0


def _grown_extent(extent: np.ndarray | None, X: np.ndarray) -> np.ndarray:
    """[2, d] the smallest and largest input of a model's pairs once X [N, d] joins them (None: no pairs)."""
    low, high = X.min(axis=0), X.max(axis=0)
    if extent is not None:
        low, high = np.minimum(extent[0], low), np.maximum(extent[1], high)
    return np.stack([low, high])


def new_model_noise_variance(base_noise: float, informed_noises) -> float:
    """The noise variance a new local model starts from under ``new_model_noise="median"``.

    The median of the base model's noise variance and those of the local models given at least M pairs
    (``informed_noises``). The data's noise is one property of the sensors, the same in every region,
    and each model's estimate of it is biased upwards by whatever that model cannot fit: a base model
    whose M inducing inputs cannot hold the whole domain explains the rest as noise (docs/choices.md).
    The median of the estimates of models with enough pairs resists both that and a local model that
    fits a few pairs too closely; with no informed local model it is the base model's.

    :param base_noise: the base model's noise variance.
    :param informed_noises: the noise variances of the informed local models (possibly none).
    """
    return float(np.median([float(base_noise), *map(float, informed_noises)]))


def _model_metric(model: LazyOSGPR) -> np.ndarray:
    """[d] the metric W of ``model``'s kernel (see :func:`_metric`), read from its values while it can."""
    rbf = model.rbf
    if rbf is None:
        return _metric(model.model.kern)
    return 1.0 / np.broadcast_to(rbf.lengthscale, (model.input_dim,)) ** 2


def _metric(kern) -> np.ndarray:
    """[d] ``1 / lengthscale^2`` of ``kern`` or of the first of its parts that has a lengthscale."""
    parts = [kern] + list(getattr(kern, "parts", []))
    for part in parts:
        if hasattr(part, "lengthscale"):
            lengthscale = np.broadcast_to(np.asarray(part.lengthscale, dtype=float), (kern.input_dim,))
            return 1.0 / lengthscale**2
    raise ValueError(f"kernel {kern.name!r} has no lengthscale to define the metric W of eq. (11)")
