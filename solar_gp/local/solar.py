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
from ..gp.linalg import single_threaded
from ..gp.osgpr import next_inducing_inputs
from ..gp.training import train
from ..validation import as_count, as_matrix, matching_rows
from .mixture import WEIGHTING_RULES, check_rule, mixture_predict
from .partition import CAP_POLICIES, Partition
from .snapshot import PredictorSnapshot

logger = logging.getLogger(__name__)

SEEDING_RULES = ("hyperparameters", "posterior")
"""How a new local model starts (see :class:`SolarGP`)."""

SOLAR_WEIGHTING_RULES = (*WEIGHTING_RULES, "local_precision")
"""The mixture rules of :mod:`solar_gp.local.mixture`, and ``"local_precision"``, which depends on w_gen."""

LOCAL_PRECISION_SHARPNESS = 4.0
"""``c`` of ``"local_precision"``: weights ``exp(-c d_k^2 / d_gen^2) / V_k`` (see :class:`SolarGP`)."""


@dataclass(frozen=True)
class _State:
    """Everything an update replaces, swapped in one assignment so a failed update changes nothing."""

    base: OSGPR
    local: tuple[OSGPR, ...]
    partition: Partition
    num_dropped: int
    rng: np.random.Generator  # advanced by this state's choices of inducing inputs


class SolarGP:
    """Sparse Online Locally Adaptive Regression with Gaussian Processes: a streaming regressor.

    :param num_inducing: M, inducing inputs per local model.
    :param w_gen: new-model threshold of §III-2: a pair opens a model when max_k w_k < w_gen (eq. 11).
    :param kernel: GPy kernel with a ``lengthscale`` (copied for every model); ``RBF(d, ARD=True)`` by
        default. Its lengthscales in the base model define the metric W.
    :param weighting: mixture rule: ``"local_precision"`` (the default) or one of
        :data:`solar_gp.local.mixture.WEIGHTING_RULES`. ``"local_precision"`` is ``"precision"``
        (``w_k / V_k``) with proximity measured in units of the model-generation distance:
        ``p_k ∝ w_k^g / V_k``, ``g = c / (-log w_gen)`` (``c = LOCAL_PRECISION_SHARPNESS``), that is
        ``exp(-c d_k^2 / d_gen^2) / V_k`` for a query at W-distance ``d_k`` from centre k, where a pair
        at ``d_gen`` from every centre opens a model. At a high w_gen every ``w_k`` is close to 1 and
        plain ``"precision"`` blends in confident models trained elsewhere; ``"nearest"`` (the largest
        ``w_k`` alone) ignores how well the nearest model is trained. On the Table I cases and three
        larger paths at w_gen 0.98, ``"local_precision"`` was 2-4 times better than ``"precision"`` in
        every case and better than or level with ``"nearest"``; on the growing sine (w_gen 0.5) it was
        better than both on three seeds of three (README "Measured choices"). The paper's eq. (17)
        (``"paper"``, ``w_k exp(-V_k)``) barely separates a good model from a bad one when variances
        are small: on the Table I cases it was 1.7 to 230 times worse than ``"precision"``.
    :param top_k: models combined by the ``"top_k"`` and ``"inverse_variance"`` rules.
    :param max_models: cap on the number of local models, None for none. With a cap reached, a pair that
        would open a model goes to the nearest one (``on_cap="nearest"``), or is left out of every local
        model with a logged warning and counted in :attr:`num_dropped` (``on_cap="drop"``, the published
        code's behaviour, which it did silently); the base model learns it either way.
    :param on_cap: ``"nearest"`` or ``"drop"``, see ``max_models``.
    :param base_inducing: inducing inputs of the base model; ``num_inducing`` by default.
    :param new_model_seeding: the two readings of §III-3 "seed it with the current base model".
        ``"posterior"`` (default, the authors' code): the new model takes the base model's posterior as
        its streaming prior, and its hyperparameters; its inducing inputs are its first pairs, filled up
        to M with the base model's nearest inducing inputs;
        ``"hyperparameters"``: it takes only the base model's kernel and noise and starts a first-batch
        bound on its own few pairs. On the Table I cases the posterior reading gave the better first
        pass in all six (circle 9.6 against 17.8 mm), a frozen pass better in three and worse in three
        (all under 0.5 mm), and no failure like the 38 mm frozen pass of hyperparameter-only seeding on
        one star seed (README, "Measured choices").
    :param inducing_refresh: fraction of an updated model's inducing inputs replaced by new pairs
        before optimisation ("incorporating new data as part of the initial support points can help
        bias towards newer data", §III-3); 0 keeps the previous inducing inputs (the paper's "typically").
        A model with fewer than M inducing inputs always grows towards M from its new pairs.
    :param max_iters: optimiser iterations for each model at each update.
    :param noise_variance: initial Gaussian noise variance of the first model.
    :param seed: seed of the random choices of inducing inputs.
    """

    def __init__(
        self,
        num_inducing: int = 25,
        w_gen: float = 0.8,
        *,
        kernel=None,
        weighting: str = "local_precision",
        top_k: int | None = None,
        max_models: int | None = None,
        on_cap: str = "nearest",
        base_inducing: int | None = None,
        new_model_seeding: str = "posterior",
        inducing_refresh: float = 0.0,
        max_iters: int = 200,
        noise_variance: float = 1e-2,
        seed: int | None = None,
    ):
        as_count(num_inducing, "num_inducing")
        as_count(base_inducing if base_inducing is not None else num_inducing, "base_inducing")
        if not 0.0 <= w_gen <= 1.0:
            raise ValueError(f"w_gen must be in [0, 1], got {w_gen!r}")
        if weighting == "local_precision":
            check_rule("precision", top_k)
        elif weighting in WEIGHTING_RULES:
            check_rule(weighting, top_k)
        else:
            raise ValueError(f"unknown weighting rule {weighting!r}; valid rules are {SOLAR_WEIGHTING_RULES}")
        if max_models is not None:
            as_count(max_models, "max_models")
        if on_cap not in CAP_POLICIES:
            raise ValueError(f"on_cap must be one of {CAP_POLICIES}, got {on_cap!r}")
        if new_model_seeding not in SEEDING_RULES:
            raise ValueError(f"new_model_seeding must be one of {SEEDING_RULES}, got {new_model_seeding!r}")
        if not 0.0 <= inducing_refresh <= 1.0:
            raise ValueError(f"inducing_refresh must be in [0, 1], got {inducing_refresh!r}")
        as_count(max_iters, "max_iters", minimum=0)
        if not noise_variance > 0:
            raise ValueError(f"noise_variance must be positive, got {noise_variance!r}")
        if kernel is not None:
            _metric(kernel)
        self.num_inducing = int(num_inducing)
        self.base_inducing = int(base_inducing if base_inducing is not None else num_inducing)
        self.w_gen = float(w_gen)
        self.kernel = kernel
        self.weighting = weighting
        self.top_k = top_k
        self.max_models = max_models
        self.on_cap = on_cap
        self.new_model_seeding = new_model_seeding
        self.inducing_refresh = float(inducing_refresh)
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
        likelihood = GPy.likelihoods.Gaussian(variance=self.noise_variance)
        rng = np.random.default_rng(self.seed)
        first = self._optimized(
            OSGPR(X, Y, kernel, _subset(X, self.num_inducing, rng), likelihood=likelihood, name="local_0")
        )
        base = (
            first.copy()
            if self.base_inducing == self.num_inducing
            else self._optimized(
                OSGPR(
                    X,
                    Y,
                    first.kern.copy(),
                    _subset(X, self.base_inducing, rng),
                    likelihood=first.likelihood.copy(),
                )
            )
        )
        base.name = "base"
        partition = Partition(centers=X.mean(axis=0, keepdims=True), counts=[X.shape[0]])
        self._state = _State(base=base, local=(first,), partition=partition, num_dropped=0, rng=rng)
        logger.info(
            "initialised on %d pairs: M=%d, base M=%d", X.shape[0], self.num_inducing, self.base_inducing
        )

    @single_threaded
    def update(self, X, Y) -> None:
        """Learn a batch of new pairs (§III-2, §III-3).

        The base model is updated and optimised with every pair and W refreshed from it; each pair then
        goes to its nearest local model or opens a new one (eq. 11); every local model that received
        pairs is updated from its own previous state (a new one from the base model) and optimised.
        If anything fails, the exception propagates and the model is exactly as before.

        :param X: [N, d] new inputs.
        :param Y: [N, R] new outputs.
        """
        state = self._require_state()
        X = as_matrix(X, "X", columns=self.input_dim)
        Y = as_matrix(Y, "Y", columns=self.output_dim)
        matching_rows(X, Y)
        rng = copy.deepcopy(state.rng)
        base = self._optimized(
            state.base.update(
                X,
                Y,
                Z=next_inducing_inputs(
                    state.base.Z.values, X, self.base_inducing, self.inducing_refresh, rng
                ),
            )
        )
        labels, partition = state.partition.assign(
            X, _metric(base.kern), self.w_gen, max_models=self.max_models, on_cap=self.on_cap
        )
        local = list(state.local)
        for k in np.unique(labels[labels >= 0]):
            Xk, Yk = X[labels == k], Y[labels == k]
            if k < len(state.local):
                local[k] = self._optimized(
                    local[k].update(
                        Xk,
                        Yk,
                        Z=next_inducing_inputs(
                            local[k].Z.values, Xk, self.num_inducing, self.inducing_refresh, rng
                        ),
                    )
                )
            else:
                local.append(self._new_local(base, Xk, Yk, k, rng))
        num_new = len(local) - len(state.local)
        if num_new:
            logger.info("opened %d new local model(s): %d in all", num_new, len(local))
        self._state = _State(
            base=base,
            local=tuple(local),
            partition=partition,
            num_dropped=state.num_dropped + int(np.sum(labels < 0)),
            rng=rng,
        )

    def _new_local(self, base: OSGPR, X, Y, k: int, rng: np.random.Generator) -> OSGPR:
        """A new local model k for its first pairs (X, Y), seeded by ``new_model_seeding`` (§III-3)."""
        Z = _subset(X, self.num_inducing, rng)
        if self.new_model_seeding == "posterior":
            closest = np.argsort(np.sum((base.Z.values - X.mean(axis=0)) ** 2, axis=1))
            model = base.update(
                X, Y, Z=np.vstack([Z, base.Z.values[closest[: self.num_inducing - Z.shape[0]]]])
            )
        else:
            model = OSGPR(X, Y, base.kern.copy(), Z, likelihood=base.likelihood.copy())
        model.name = f"local_{k}"
        return self._optimized(model)

    def _optimized(self, model: OSGPR) -> OSGPR:
        train(model, self.max_iters)
        return model

    # ------------------------------------------------------------------ prediction

    def predict(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Mixture prediction over the local models, weighted by the ``weighting`` rule.

        :param X: [N, d] queries.
        :returns: ``(mean, var)``, each [N, R]; ``var`` is the variance of the mixture, noise included.
        """
        state = self._require_state()
        X = as_matrix(X, "X", columns=self.input_dim)
        rule, metric = self._mixture_rule()
        return mixture_predict(
            state.local, state.partition.centers, metric, X, weighting=rule, top_k=self.top_k
        )

    def snapshot(self) -> PredictorSnapshot:
        """A frozen, picklable numpy predictor equal to :meth:`predict` (see :class:`PredictorSnapshot`)."""
        state = self._require_state()
        rule, metric = self._mixture_rule()
        return PredictorSnapshot.from_models(
            state.local, state.partition.centers, metric, weighting=rule, top_k=self.top_k
        )

    def _mixture_rule(self) -> tuple[str, np.ndarray]:
        """The rule of :mod:`~solar_gp.local.mixture` and the metric [d] the mixture weighs with.

        ``"local_precision"`` is ``"precision"`` under the metric ``g W``: ``w_k^g`` is the proximity
        of eq. (11) under ``g W``. Its limits: at w_gen 1 (``g`` infinite) the nearest model alone; at
        w_gen 0 no second model ever opens, and plain precision weighting is as good as any.
        """
        if self.weighting != "local_precision":
            return self.weighting, self.W
        if self.w_gen >= 1.0:
            return "nearest", self.W
        if self.w_gen <= 0.0:
            return "precision", self.W
        return "precision", LOCAL_PRECISION_SHARPNESS / -np.log(self.w_gen) * self.W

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
        """The base model: one streaming sparse GP over all pairs, the source of W."""
        return self._require_state().base

    @property
    def local_models(self) -> tuple[OSGPR, ...]:
        """The K local models."""
        return self._require_state().local

    @property
    def num_models(self) -> int:
        """K, the number of local models."""
        return len(self._require_state().local)

    @property
    def centers(self) -> np.ndarray:
        """[K, d] centres of the local models: running means of their pairs."""
        return self._require_state().partition.centers

    @property
    def pair_counts(self) -> np.ndarray:
        """[K] the number of pairs each local model has received."""
        return self._require_state().partition.counts

    @property
    def num_dropped(self) -> int:
        """Pairs left out of every local model under ``on_cap="drop"``."""
        return self._require_state().num_dropped

    @property
    def W(self) -> np.ndarray:
        """[d] the diagonal of the metric of eq. (11), 1 / lengthscale^2 of the base model."""
        return _metric(self._require_state().base.kern)

    @property
    def input_dim(self) -> int:
        """d."""
        return self._require_state().base.input_dim

    @property
    def output_dim(self) -> int:
        """R."""
        return self._require_state().base.output_dim


def _subset(X: np.ndarray, M: int, rng: np.random.Generator) -> np.ndarray:
    """min(M, N) distinct rows of X, chosen at random: initial inducing inputs."""
    return X[rng.choice(X.shape[0], min(M, X.shape[0]), replace=False)].copy()


def _metric(kern) -> np.ndarray:
    """[d] ``1 / lengthscale^2`` of ``kern`` or of the first of its parts that has a lengthscale."""
    parts = [kern] + list(getattr(kern, "parts", []))
    for part in parts:
        if hasattr(part, "lengthscale"):
            lengthscale = np.broadcast_to(np.asarray(part.lengthscale, dtype=float), (kern.input_dim,))
            return 1.0 / lengthscale**2
    raise ValueError(f"kernel {kern.name!r} has no lengthscale to define the metric W of eq. (11)")
