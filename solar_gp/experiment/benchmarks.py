"""Speed benchmarks whose figures docs/benchmarks.md reports: prediction latency, training cost vs data.

Both time in one process, side by side, so that ratios hold on a shared, noisy machine; they return
their measurements and leave printing to the caller (``solar-gp bench``).

- :func:`predict_latency`: ``PredictorSnapshot.predict`` against GPy's own ``predict`` on K seeded
  ``GPy.models.SparseGPRegression`` models (random data and hyperparameters: valid GPy posteriors).
- :func:`update_cost`: a SolarGP update against SGPR retrained from scratch
  (:class:`solar_gp.baselines.BatchSGPR`) after more and more pairs.
- :func:`update_comparison`: the SolarGP updates of teleoperation cases replayed through GPy's
  training path and through the lean path (:mod:`solar_gp.gp.lean`), from the same models and data.
- :func:`lag_benchmark`: a parallel-runtime case (Fig. 5) with its trainer slowed artificially, with
  and without an update budget (docs/runtime.md, "Stability under lag").
"""

from __future__ import annotations

import copy
import gc
import math
import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import GPy
import numpy as np

from ..baselines import BatchSGPR
from ..gp.lean import lean_path
from ..local.mixture import mixture_predict
from ..local.snapshot import PredictorSnapshot
from ..local.solar import SolarGP, mixture_rule
from ..teleop import Trainer, UpdateBudget, run_teleop, teleoperate
from ..teleop.loop import prepare_run
from .runner import TeleopConfig, build_model, build_robot, build_waypoints, case_waypoints, run_options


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


LAG_SLOWDOWNS = (1.0, 2.0, 4.0, 8.0)
"""The slow-down factors :func:`lag_benchmark` runs by default (1: the trainer unslowed)."""


@dataclass(frozen=True)
class LagRun:
    """One run of :func:`lag_benchmark`: a case in the parallel runtime, its trainer slowed.

    RMSEs in metres, durations in seconds; medians over the run's successful updates (NaN without
    any).
    """

    budget: str  # the name of the budget the run had (a key of lag_benchmark's budgets)
    slowdown: float  # the trainer's artificial slow-down factor (1: unslowed)
    seed: int
    frozen_rmse: float
    last_train_pass_rmse: float
    num_models: int  # local models at the end
    num_updates: int  # successful updates over the run, the final one at close included
    median_update_seconds: float  # the slow-down included
    median_update_pairs: float  # pairs learned per update
    median_iterations: float  # optimiser iterations an update was allowed
    most_update_pairs: int  # the most pairs an update learned while training ran (the final one aside)
    final_update_pairs: int  # pairs the final update (when training stops) learned
    median_checkpoint_seconds: float  # pickling the model after an update, in the trainer process
    median_checkpoint_bytes: float
    num_faults: int
    run_seconds: float  # wall time of the whole run


def lag_benchmark(
    case: TeleopConfig,
    budgets: Mapping[str, UpdateBudget | None],
    *,
    slowdowns: Sequence[float] = LAG_SLOWDOWNS,
    seeds: Sequence[int] = (0,),
    progress: Callable[[LagRun], None] | None = None,
) -> list[LagRun]:
    """Run ``case`` in the parallel runtime with the trainer slowed by each factor, under each budget.

    The trainer (:class:`~solar_gp.teleop.runtime.Trainer`) learns at least ``case.loop.train_every``
    pairs an update; after each update it sleeps ``slowdown - 1`` times the update's duration, so that
    it learns ``slowdown`` times slower than the machine allows. Runs are made budget by budget, then
    slow-down by slow-down, then seed by seed, one at a time; each is paced in wall-clock time at
    ``case.loop.rate_hz``, so its figures depend on the machine's load.

    :param case: a case with ``loop.rate_hz`` set (e.g. ``configs/fig5_baxter.yaml``).
    :param budgets: name -> the update budget of the runs so named (None: no bound).
    :param slowdowns: factors >= 1.
    :param seeds: the seeds of each budget and factor (the model's and the loop's).
    :param progress: called with each run as it ends.
    """
    if case.loop.rate_hz is None:
        raise ValueError(
            f"case {case.name!r} has no loop.rate_hz: the lag benchmark runs the parallel runtime"
        )
    if not budgets:
        raise ValueError("budgets must name at least one budget")
    runs = []
    for name, budget in budgets.items():
        for slowdown in slowdowns:
            for seed in seeds:
                runs.append(_lag_run(case, name, budget, float(slowdown), int(seed)))
                if progress is not None:
                    progress(runs[-1])
    return runs


def _lag_run(
    case: TeleopConfig, name: str, budget: UpdateBudget | None, slowdown: float, seed: int
) -> LagRun:
    """One run of :func:`lag_benchmark`."""
    robot = build_robot(case.robot)
    waypoints = case_waypoints(case)
    np.random.seed(seed)
    model = build_model(case.model, seed)
    start = time.perf_counter()
    setup = prepare_run(model, robot, waypoints, **run_options(case, seed))
    trainer = Trainer(model, min_batch=case.loop.train_every, budget=budget, slowdown=slowdown)
    result, _ = teleoperate(trainer, setup, period=1.0 / case.loop.rate_hz)
    seconds = time.perf_counter() - start
    learned = [report for report in trainer.reports if not report.failed]
    summary = result.summary()

    def median(values) -> float:
        values = [value for value in values if value is not None]
        return float(np.median(values)) if values else math.nan

    return LagRun(
        budget=name,
        slowdown=slowdown,
        seed=seed,
        frozen_rmse=summary["frozen_rmse"],
        last_train_pass_rmse=summary["last_train_pass_rmse"],
        num_models=summary["num_models"],
        num_updates=len(learned),
        median_update_seconds=median(report.seconds for report in learned),
        median_update_pairs=median(report.num_pairs for report in learned),
        median_iterations=median(report.iterations for report in learned),
        most_update_pairs=max((report.num_pairs for report in learned[:-1]), default=0),
        final_update_pairs=learned[-1].num_pairs if learned else 0,
        median_checkpoint_seconds=median(report.checkpoint_seconds for report in learned),
        median_checkpoint_bytes=median(report.checkpoint_bytes for report in learned),
        num_faults=len(result.faults),
        run_seconds=seconds,
    )
