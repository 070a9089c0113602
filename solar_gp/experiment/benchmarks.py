"""Speed benchmarks whose figures docs/benchmarks.md reports: prediction latency, training cost vs data.

Both time in one process, side by side, so that ratios hold on a shared, noisy machine; they return
their measurements and leave printing to the caller (``solar-gp bench``).

- :func:`predict_latency`: ``PredictorSnapshot.predict`` against GPy's own ``predict`` on K seeded
  ``GPy.models.SparseGPRegression`` models (random data and hyperparameters: valid GPy posteriors).
- :func:`update_cost`: a SolarGP update against SGPR retrained from scratch
  (:class:`solar_gp.baselines.BatchSGPR`) after more and more pairs.
- :func:`update_comparison`: the SolarGP updates of teleoperation cases replayed through GPy's
  training path and through the lean path (:mod:`solar_gp.gp.lean`), from the same models and data.
"""

from __future__ import annotations

import copy
import gc
import statistics
import time
from dataclasses import dataclass

import GPy
import numpy as np

from ..baselines import BatchSGPR
from ..gp.lean import lean_path
from ..local.mixture import mixture_predict
from ..local.snapshot import PredictorSnapshot
from ..local.solar import SolarGP, mixture_rule
from ..teleop import run_teleop
from .runner import TeleopConfig, build_robot, build_waypoints


@dataclass(frozen=True)
class PredictLatency:
    """Per-call wall times of each timed prediction, and how far the snapshot is from the reference."""

    times_ns: dict[str, np.ndarray]  # name -> [calls] nanoseconds
    max_abs_difference: float  # snapshot against mixture_predict, mean and variance, on a batch


def _random_sparse_gps(rng, num_models, num_inducing, input_dim, num_outputs):
    """K sparse GPs on random data around random centers; returns (models, centers [K, d], W [d])."""
    centers = rng.uniform(-2.0, 2.0, size=(num_models, input_dim))
    models = []
    for c in centers:
        X = c + 0.5 * rng.normal(size=(4 * num_inducing, input_dim))
        Y = np.sin(X @ rng.normal(size=(input_dim, num_outputs)))
        Y += 0.05 * rng.normal(size=Y.shape)
        kernel = GPy.kern.RBF(
            input_dim,
            variance=rng.uniform(0.5, 2.0),
            ARD=True,
            lengthscale=rng.uniform(0.3, 1.5, size=input_dim),
        )
        model = GPy.models.SparseGPRegression(X, Y, kernel, Z=X[:num_inducing].copy())
        model.likelihood.variance = rng.uniform(0.005, 0.05)
        models.append(model)
    return models, centers, 1.0 / rng.uniform(0.3, 1.5, size=input_dim) ** 2


def _time_calls(fn, inputs, repeats: int) -> np.ndarray:
    """[repeats] wall times in ns of ``fn(x)``, cycling through ``inputs`` after a warm-up, GC off."""
    for i in range(max(repeats // 10, 10)):
        fn(inputs[i % len(inputs)])
    times = np.empty(repeats)
    gc.disable()
    try:
        for i in range(repeats):
            x = inputs[i % len(inputs)]
            start = time.perf_counter_ns()
            fn(x)
            times[i] = time.perf_counter_ns() - start
    finally:
        gc.enable()
    return times


def predict_latency(
    *,
    num_models: int = 10,
    num_inducing: int = 25,
    input_dim: int = 3,
    num_outputs: int = 8,
    batch: int = 1000,
    repeats: int = 20000,
    weighting: str = "precision",
    w_gen: float = 0.98,
    seed: int = 0,
) -> PredictLatency:
    """Time one query and a batch through the snapshot, one GPy predict, GPy's loop and the reference.

    Single queries cycle through 256 distinct arrays, so that GPy's kernel cache never answers.

    :param weighting: a SolarGP weighting rule (:data:`~solar_gp.local.solar.SOLAR_WEIGHTING_RULES`).
    :param w_gen: the new-model threshold that ``"local_precision"`` measures proximity by.
    """
    rng = np.random.default_rng(seed)
    models, centers, W = _random_sparse_gps(rng, num_models, num_inducing, input_dim, num_outputs)
    weighting, gain = mixture_rule(weighting, w_gen)
    W = gain * W
    snapshot = PredictorSnapshot.from_models(models, centers, W, weighting=weighting)
    pool = [centers[rng.integers(num_models)] + rng.normal(size=(1, input_dim)) for _ in range(256)]
    batches = [rng.uniform(-2.5, 2.5, size=(batch, input_dim)) for _ in range(4)]
    few = max(repeats // 20, 50)

    def reference(X):
        return mixture_predict(models, centers, W, X, weighting=weighting)

    def gpy_loop(X):
        return [model.predict(X) for model in models]

    times = {
        "snapshot.predict, 1 query": _time_calls(snapshot.predict, pool, repeats),
        "GPy SparseGPRegression.predict, 1 model, 1 query": _time_calls(models[0].predict, pool, few * 4),
        f"GPy predict looped over the {num_models} models, 1 query": _time_calls(gpy_loop, pool, few),
        "mixture_predict (reference), 1 query": _time_calls(reference, pool, few),
        f"snapshot.predict, {batch} queries in one call": _time_calls(snapshot.predict, batches, 50),
        f"mixture_predict (reference), {batch} queries": _time_calls(reference, batches, 20),
    }
    difference = max(
        float(np.max(np.abs(a - b))) for a, b in zip(snapshot.predict(batches[0]), reference(batches[0]))
    )
    return PredictLatency(times, difference)


@dataclass(frozen=True)
class UpdateCost:
    """One size of :func:`update_cost`: medians in seconds after ``pairs_seen`` pairs."""

    pairs_seen: int
    num_models: int  # SolarGP's local models at that point
    solar_seconds: float
    refit_seconds: float
    refit_evaluations: int  # the most L-BFGS function evaluations a timed refit used


def _smooth_map(rng, n):
    """n pairs of a smooth 2-D -> 4-D map on a bounded region (revisited, as a robot's workspace is)."""
    X = rng.uniform(-1.0, 1.0, (n, 2))
    Y = np.hstack([np.sin(2 * X), np.cos(3 * X)])
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def _median_seconds(update, batches) -> float:
    durations = []
    for X, Y in batches:
        start = time.perf_counter()
        update(X, Y)
        durations.append(time.perf_counter() - start)
    return statistics.median(durations)


REFIT_REPEATS = 3
"""Refits timed at each size by :func:`update_cost` (each after a fresh fit on all pairs so far)."""


def update_cost(
    pairs: tuple[int, ...] = (330, 1000, 5000, 20000),
    *,
    batch: int = 10,
    repeats: int = 5,
    num_inducing: int = 25,
    max_iters: int = 10,
    refit_max_iters: int = 200,
    seed: int = 0,
) -> list[UpdateCost]:
    """SolarGP's update of ``batch`` pairs against the SGPR refit, after each count of ``pairs`` seen.

    SolarGP streams the pairs (w_gen 0.5, ``max_iters`` warm-started iterations per model); at each
    count it times ``repeats`` updates (median). The refit is timed as ``BatchSGPR.update`` (all pairs
    so far plus the batch, inducing inputs drawn afresh, up to ``refit_max_iters`` iterations) on
    the first ``REFIT_REPEATS`` of those batches (median), each from a fresh fit on the pairs before it.

    :param pairs: increasing counts of pairs seen (each at least 30, the initial batch).
    """
    if not pairs or any(b <= a for a, b in zip(pairs, pairs[1:])) or pairs[0] < 30:
        raise ValueError(f"pairs must be increasing counts of at least 30, got {pairs}")
    rng = np.random.default_rng(seed)
    solar = SolarGP(num_inducing, 0.5, max_iters=max_iters, seed=seed)
    solar.initialize(*_smooth_map(rng, 30))
    seen, X_all, Y_all, rows = 30, [], [], []
    for target in pairs:
        while seen < target:
            X, Y = _smooth_map(rng, min(250, target - seen))
            solar.update(X, Y)
            X_all.append(X)
            Y_all.append(Y)
            seen += X.shape[0]
        batches = [_smooth_map(rng, batch) for _ in range(repeats)]
        solar_seconds = _median_seconds(solar.update, batches)
        refit = BatchSGPR(num_inducing, max_iters=refit_max_iters, seed=seed)
        refit_seconds, evaluations = [], []
        for X, Y in batches[:REFIT_REPEATS]:
            refit.initialize(np.vstack(X_all), np.vstack(Y_all))
            refit_seconds.append(_median_seconds(refit.update, [(X, Y)]))
            evaluations.append(refit.model.optimization_runs[-1].funct_eval)
        X_all += [X for X, _ in batches]
        Y_all += [Y for _, Y in batches]
        seen += batch * repeats
        rows.append(
            UpdateCost(
                target, solar.num_models, solar_seconds, statistics.median(refit_seconds), max(evaluations)
            )
        )
    return rows


@dataclass(frozen=True)
class UpdateComparison:
    """One case of :func:`update_comparison`: each update timed on both training paths, in seconds."""

    case: str
    models_trained: np.ndarray  # [U] models each update trained (the base model and the local ones)
    gpy_seconds: np.ndarray  # [U] wall time of each update through GPy's path (today's)
    lean_seconds: np.ndarray  # [U] the same updates through the lean path
    gpy_cpu_seconds: np.ndarray  # [U] CPU time of this thread, GPy's path
    lean_cpu_seconds: np.ndarray  # [U] CPU time of this thread, the lean path
    max_mean_difference: float  # the largest |mean| difference of the two paths' models on the batches


def _recorded_updates(case: TeleopConfig, seed: int) -> list[tuple[SolarGP, np.ndarray, np.ndarray]]:
    """``(model before, X, Y)`` of every update of one run of ``case`` (lean path), in order."""
    if case.model.kind != "solar":
        raise ValueError(f"case {case.name!r} has a {case.model.kind!r} model; the comparison needs SolarGP")
    records = []

    class Recording(SolarGP):
        def update(self, X, Y, *args, **kwargs):
            records.append((copy.deepcopy(self), np.array(X), np.array(Y)))
            super().update(X, Y, *args, **kwargs)

    robot = build_robot(case.robot)
    q0 = np.asarray(case.q0, dtype=float)
    waypoints = build_waypoints(case.trajectory, robot.fk(q0[np.newaxis, :])[0])
    loop = case.loop
    run_teleop(
        Recording(**{"seed": seed, **case.model.params}),
        robot,
        waypoints,
        q0=q0,
        rng=seed,
        num_init=loop.num_init,
        init_jitter_degrees=loop.init_jitter_degrees,
        train_every=loop.train_every,
        num_train_passes=loop.num_train_passes,
        frozen_pass=False,
    )
    return records


def _timed_update(model: SolarGP, X: np.ndarray, Y: np.ndarray, lean: bool) -> tuple[SolarGP, float, float]:
    """A copy of ``model`` updated with (X, Y) on one path, its wall and CPU seconds (GC off)."""
    twin = copy.deepcopy(model)
    gc.collect()
    gc.disable()
    try:
        with lean_path(lean):
            wall, cpu = time.perf_counter(), time.thread_time()
            SolarGP.update(twin, X, Y)
            cpu, wall = time.thread_time() - cpu, time.perf_counter() - wall
    finally:
        gc.enable()
    return twin, wall, cpu


def update_comparison(cases: list[TeleopConfig], *, seed: int = 0) -> list[UpdateComparison]:
    """Every SolarGP update of each case, replayed through GPy's path and the lean path.

    Each case runs once as the teleoperation loop runs it (its training passes, the lean path), and
    the model before each update is kept with the update's pairs; each kept update is then made twice
    from a copy of that model, through GPy's path (``lean_path(False)``: GPy's kernels and optimiser,
    today's path) and through the lean path, alternating which goes first.

    :param cases: teleoperation cases with a ``solar`` model (e.g. ``configs/table1/*.yaml``).
    :param seed: the seed of the run (the model's and the loop's).
    """
    comparisons = []
    for case in cases:
        rows = []
        for i, (model, X, Y) in enumerate(_recorded_updates(case, seed)):
            timed = {}
            for lean in (False, True) if i % 2 == 0 else (True, False):
                timed[lean] = _timed_update(model, X, Y, lean)
            (gpy, *gpy_times), (lean_model, *lean_times) = timed[False], timed[True]
            before, after = model.pair_counts, lean_model.pair_counts
            trained = 1 + int(np.sum(after[: before.size] > before)) + after.size - before.size
            difference = float(np.max(np.abs(gpy.predict(X)[0] - lean_model.predict(X)[0])))
            rows.append((trained, *gpy_times, *lean_times, difference))
        trained, gpy_wall, gpy_cpu, lean_wall, lean_cpu, difference = (np.array(c) for c in zip(*rows))
        comparisons.append(
            UpdateComparison(
                case.name, trained, gpy_wall, lean_wall, gpy_cpu, lean_cpu, float(np.max(difference))
            )
        )
    return comparisons
