"""The scenario suite: SOLAR-GP at its defaults against single-model baselines, in every regime it meets.

A scenario (one ``configs/scenarios/<name>.yaml``, read into :class:`ScenarioConfig`) is either

- a *stream*: seeded batches of (input, output) pairs drawn region by region from a growing domain
  (:class:`StreamConfig`), scored by RMSE against the noise-free map on a held-out test set over the
  whole domain, and by relative RMSE (RMSE / std of the test outputs); or
- a *teleop* task (:class:`TeleopTask`): the sequential teleoperation loop of :mod:`solar_gp.teleop`
  run through :func:`~solar_gp.experiment.runner.run_case`, training passes then a frozen pass that
  revisits everything, scored by the frozen pass's RMSE.

Each scenario compares the methods of :data:`METHODS`: SOLAR-GP at its defaults
(``SolarGP(num_inducing=M)`` plus only what the scenario must set, plus the caller's ``settings``), its
base model alone, one streaming SGP of the same M, one holding SOLAR-GP's total inducing count (known
only after the SOLAR-GP run, so run in a second round, and shared by the settings that end with the
same count), and the SGPR refit where affordable.
Runs are stored in the resumable result store of :mod:`.sweep`; :func:`run_scenarios` runs them and
returns :class:`ScenarioResults`, whose :meth:`~ScenarioResults.targets` computes the target checks of
docs/scenarios.md.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..encoding import AngleEncoder
from ..local import SolarGP
from ..metrics import rmse, tracking_errors
from .config import load_config, to_mapping
from .runner import (
    LoopConfig,
    ModelConfig,
    RobotConfig,
    TeleopConfig,
    TrajectoryConfig,
    build_model,
    build_robot,
    build_waypoints,
    run_case,
)
from .sweep import StoredRun, execute_all, load_records, setting_label

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "configs" / "scenarios"
"""Where the shipped scenario files live (``<name>.yaml``)."""

SOLAR, BASE, SSGP, SSGP_TOTAL, SGPR = "SOLAR-GP", "base alone", "SSGP (M)", "SSGP (total M)", "SGPR refit (M)"
METHODS = (SOLAR, BASE, SSGP, SSGP_TOTAL, SGPR)
"""The methods each scenario compares, in table order."""

COMPARATORS = {"ssgp": (SSGP, "streaming_sgp"), "sgpr": (SGPR, "batch_sgpr")}
"""Comparators that do not depend on SOLAR-GP's settings (run once per store): run name -> (method,
model kind of :data:`~solar_gp.experiment.runner.MODELS`); each is built with the scenario's M and
``baseline`` arguments."""

SINGLE_MODELS = {**COMPARATORS, "ssgp_total": (SSGP_TOTAL, "streaming_sgp")}
"""Every single-model method: the comparators and the SSGP holding SOLAR-GP's total inducing count (run
after SOLAR-GP, labelled ``ssgp_total_M<count>``, so settings with the same count share it)."""

QUICK_MAX_ITERS = 10
"""Optimiser iterations of every method in the quick form (:func:`quick_form`)."""

WITHIN = 0.05
"""Tolerance of the "at least as accurate" floors: a ratio up to 1 + WITHIN passes."""
COLLAPSE_RATIO = 3.0
"""No seed's error may exceed this multiple of the scenario's median over seeds."""
SCALE_TOLERANCE = 0.10
"""Relative RMSE at every output scale within this fraction of the unit-scale fit."""
AIM_ACCURACY_RATIO, AIM_SPEED_RATIO = 1.5, 5.0
"""The aim against one SSGP of SOLAR-GP's total M: accuracy within 1.5x at 5x lower median update time."""
AIM_REGIMES = ("growing", "tour")
"""Regimes where the aim against SSGP (total M) is checked."""


def _sine(X: np.ndarray) -> np.ndarray:
    return np.sin(X[:, :1])


def _chirp(X: np.ndarray) -> np.ndarray:
    """sin(0.2 x^2): the local frequency 0.4 x grows along the domain, so the lengthscale shrinks."""
    return np.sin(0.2 * X[:, :1] ** 2)


_WAVE_DIRECTIONS = np.array([[1.0, 0.6, -0.4], [-0.5, 0.9, 0.5]])


def _waves(X: np.ndarray) -> np.ndarray:
    """Two smooth outputs, plane waves of unit frequency: sin(a.x) and cos(b.x)."""
    d = X.shape[1]
    return np.column_stack([np.sin(X @ _WAVE_DIRECTIONS[0, :d]), np.cos(X @ _WAVE_DIRECTIONS[1, :d])])


_ARM_LINKS = (0.5, 0.4)


def _arm_fk(X: np.ndarray) -> np.ndarray:
    """Forward kinematics of a planar 2-link arm (links 0.5 m, 0.4 m): joint angles in, position out."""
    a, b = _ARM_LINKS
    return np.column_stack(
        [
            a * np.cos(X[:, 0]) + b * np.cos(X[:, 0] + X[:, 1]),
            a * np.sin(X[:, 0]) + b * np.sin(X[:, 0] + X[:, 1]),
        ]
    )


STREAM_FUNCTIONS: dict[str, tuple[Callable[[np.ndarray], np.ndarray], tuple[int, ...]]] = {
    "sine": (_sine, (1,)),
    "chirp": (_chirp, (1,)),
    "waves": (_waves, (1, 2, 3)),
    "arm_fk": (_arm_fk, (2,)),
}
"""Maps a stream may name: name -> (function [N, d] -> [N, R], the input dimensions it takes)."""

DOMAIN_DIMS = {"interval": 1, "disc": 2, "ball": 3}
"""Input dimension of each stream domain."""


@dataclass(frozen=True)
class StreamConfig:
    """A seeded stream of batches over a domain that grows region by region.

    The domain's extent grows linearly from ``start_extent`` to ``end_extent`` over the batches: batch 0
    is drawn uniformly from the domain of extent ``start_extent``, batch i > 0 uniformly from the shell
    the i-th growth added (an ``interval`` grows to the right of ``center``; a ``disc`` or ``ball`` grows
    in radius about it). Outputs are ``output_scale * (f(x) + noise * N(0, 1))``; the test set is
    ``num_test`` inputs uniform over the final domain, with noise-free outputs.
    """

    function: str = "sine"
    domain: Literal["interval", "disc", "ball"] = "interval"
    center: tuple[float, ...] | None = None  # None: the origin
    start_extent: float = 2.5
    end_extent: float = 32.5
    num_batches: int = 40
    batch_size: int = 20
    noise: float = 0.05
    output_scale: float = 1.0
    num_test: int = 500

    def __post_init__(self):
        if self.function not in STREAM_FUNCTIONS:
            raise ValueError(
                f"stream.function must be one of {sorted(STREAM_FUNCTIONS)}, got {self.function!r}"
            )
        dims = STREAM_FUNCTIONS[self.function][1]
        if self.input_dim not in dims:
            takes = " or ".join(f"{dim}-D" for dim in dims)
            raise ValueError(
                f"stream.function {self.function!r} takes {takes} inputs; domain {self.domain!r} is "
                f"{self.input_dim}-D"
            )
        if self.center is not None and len(self.center) != self.input_dim:
            raise ValueError(f"stream.center must have {self.input_dim} entries, got {len(self.center)}")
        if not 0 < self.start_extent <= self.end_extent:
            raise ValueError(
                "stream extents need 0 < start_extent <= end_extent, "
                f"got {self.start_extent} and {self.end_extent}"
            )
        for name in ("num_batches", "batch_size", "num_test"):
            if getattr(self, name) < 1:
                raise ValueError(f"stream.{name} must be at least 1, got {getattr(self, name)}")
        if self.noise < 0 or self.output_scale <= 0:
            raise ValueError(
                "stream.noise must be >= 0 and stream.output_scale > 0, "
                f"got {self.noise} and {self.output_scale}"
            )

    @property
    def input_dim(self) -> int:
        """d, the input dimension of the domain."""
        return DOMAIN_DIMS[self.domain]

    @property
    def num_pairs(self) -> int:
        """Pairs in the whole stream."""
        return self.num_batches * self.batch_size


@dataclass(frozen=True)
class TeleopTask:
    """A teleoperation task: arm, start pose, commanded path and loop (the fields of
    :class:`~solar_gp.experiment.runner.TeleopConfig` a scenario sets; the models are the suite's)."""

    robot: RobotConfig = RobotConfig()
    q0: tuple[float, ...] = (0.3, 0.9, 0.9)
    trajectory: TrajectoryConfig = TrajectoryConfig()
    loop: LoopConfig = LoopConfig()

    def case(self, name: str, model: ModelConfig) -> TeleopConfig:
        """The runner's case of this task, learned by ``model``."""
        return TeleopConfig(
            name=name, robot=self.robot, q0=self.q0, trajectory=self.trajectory, loop=self.loop, model=model
        )


@dataclass(frozen=True)
class ScenarioConfig:
    """One scenario of the suite.

    :param name: the scenario's name (its file's stem).
    :param kind: ``"stream"`` (``stream`` is used) or ``"teleop"`` (``teleop`` is used).
    :param regime: the regime it stands for (``growing``, ``tour``, ``noise``, ``coarse``,
        ``nonstationary``, ``output_scale``, ``long``); output-scale scenarios are compared with the
        one of that regime whose ``stream.output_scale`` is 1.
    :param num_inducing: M, inducing inputs per local model of SOLAR-GP and of the same-M comparators.
    :param solar: SolarGP keyword arguments the scenario must set beyond ``num_inducing`` (keep empty:
        the suite measures the defaults).
    :param baseline: keyword arguments of every comparator (streaming SGPs, SGPR refit).
    :param comparators: names of :data:`COMPARATORS` to run (leave ``sgpr`` out where it is not
        affordable, e.g. on a long stream).
    :param seeds: the seeds of the stream's draws, or of the loop and the models.
    """

    name: str = ""
    kind: Literal["stream", "teleop"] = "stream"
    regime: str = "growing"
    num_inducing: int = 25
    solar: dict[str, Any] = field(default_factory=dict)
    baseline: dict[str, Any] = field(default_factory=dict)
    comparators: tuple[str, ...] = ("ssgp", "sgpr")
    seeds: tuple[int, ...] = (0, 1, 2)
    stream: StreamConfig = StreamConfig()
    teleop: TeleopTask = TeleopTask()

    def __post_init__(self):
        if not self.name:
            raise ValueError("a scenario needs a name")
        unknown = sorted(set(self.comparators) - set(COMPARATORS))
        if unknown:
            raise ValueError(f"unknown comparator(s) {unknown} in {self.name}; valid: {sorted(COMPARATORS)}")
        if self.num_inducing < 1:
            raise ValueError(f"num_inducing must be at least 1, got {self.num_inducing}")
        if not self.seeds:
            raise ValueError(f"seeds of {self.name} must not be empty")
        if "num_inducing" in self.solar:
            raise ValueError(f"{self.name}: set num_inducing at the top level, not in solar")


def load_scenarios(
    names: Sequence[str] | None = None, directory: str | Path = SCENARIO_DIR
) -> list[ScenarioConfig]:
    """The scenarios ``names`` (default: every ``*.yaml`` in ``directory``), in the order given.

    :raises ValueError: for a name without a file (listing the available ones), a file whose ``name``
        is not its stem, and every error of the config loader.
    """
    directory = Path(directory)
    available = sorted(path.stem for path in directory.glob("*.yaml"))
    if names is None:
        names = available
    missing = [name for name in names if name not in available]
    if missing:
        raise ValueError(f"no scenario file for {missing} in {directory}; available: {available}")
    scenarios = [load_config(ScenarioConfig, directory / f"{name}.yaml") for name in names]
    for name, scenario in zip(names, scenarios):
        if scenario.name != name:
            raise ValueError(f"{name}.yaml names its scenario {scenario.name!r}: the name must be the stem")
    return scenarios


def quick_form(scenario: ScenarioConfig) -> ScenarioConfig:
    """A small, fast version of a scenario (tests, smoke runs): one seed, few batches or waypoints, one
    training pass, :data:`QUICK_MAX_ITERS` iterations for every method."""
    iterations = {"max_iters": QUICK_MAX_ITERS}
    stream = scenario.stream
    task = scenario.teleop
    return replace(
        scenario,
        seeds=scenario.seeds[:1],
        solar={**scenario.solar, **iterations},
        baseline={**scenario.baseline, **iterations},
        stream=replace(
            stream,
            num_batches=min(stream.num_batches, 4),
            batch_size=min(stream.batch_size, 20),
            num_test=100,
        ),
        teleop=replace(
            task,
            trajectory=replace(task.trajectory, num_points=min(task.trajectory.num_points, 10)),
            loop=replace(task.loop, num_train_passes=1),
        ),
    )


# ---------------------------------------------------------------------------------------------- streams


def stream_batches(config: StreamConfig, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """The stream's batches ``[(X [B, d], Y [B, R]), ...]`` for ``seed``."""
    rng = np.random.default_rng(seed)
    function = STREAM_FUNCTIONS[config.function][0]
    extents = np.linspace(config.start_extent, config.end_extent, config.num_batches)
    batches = []
    for i, outer in enumerate(extents):
        inner = 0.0 if i == 0 else extents[i - 1]
        X = _sample_shell(config, inner, outer, config.batch_size, rng)
        F = function(X)
        batches.append((X, config.output_scale * (F + config.noise * rng.standard_normal(F.shape))))
    return batches


def stream_test_set(config: StreamConfig, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``(X [T, d], F [T, R])``: inputs uniform over the final domain and their noise-free outputs."""
    rng = np.random.default_rng([seed, 1])  # independent of the stream's own draws
    X = _sample_shell(config, 0.0, config.end_extent, config.num_test, rng)
    return X, config.output_scale * STREAM_FUNCTIONS[config.function][0](X)


def _sample_shell(config: StreamConfig, inner: float, outer: float, n: int, rng) -> np.ndarray:
    """[n, d] inputs uniform between extents ``inner`` and ``outer`` of the domain about its center."""
    d = config.input_dim
    center = np.zeros(d) if config.center is None else np.asarray(config.center, dtype=float)
    if config.domain == "interval":
        return center + rng.uniform(inner, outer, (n, 1))
    radius = (inner**d + rng.uniform(size=(n, 1)) * (outer**d - inner**d)) ** (1.0 / d)
    directions = rng.standard_normal((n, d))
    return center + radius * directions / np.linalg.norm(directions, axis=1, keepdims=True)


def _stream_figures(model, predict, X_test, F_test, seconds: list[float]) -> dict:
    """A stream method's figures: RMSE and relative RMSE on the test set, update times, size."""
    error = rmse(predict(X_test)[0] - F_test)
    return {
        "rmse": error,
        "relative_rmse": error / float(np.std(F_test)),
        **_update_figures(seconds),
        "num_models": int(model.num_models) if model is not None else 1,
    }


def _update_figures(seconds: Sequence[float]) -> dict:
    """Median and 95th percentile of update durations [s] (NaN without updates)."""
    seconds = np.asarray(seconds, dtype=float)
    if seconds.size == 0:
        return {"median_update_seconds": float("nan"), "p95_update_seconds": float("nan")}
    return {
        "median_update_seconds": float(np.median(seconds)),
        "p95_update_seconds": float(np.percentile(seconds, 95)),
    }


def learn_stream(model, batches) -> list[float]:
    """Initialise ``model`` on the first batch and update it with the others; each update's duration [s].

    :param model: a SolarGP or a baseline of :mod:`solar_gp.baselines` (``initialize`` and ``update``)
    :param batches: ``[(X, Y), ...]``, as :func:`stream_batches` gives them
    """
    model.initialize(*batches[0])
    seconds = []
    for X, Y in batches[1:]:
        start = time.perf_counter()
        model.update(X, Y)
        seconds.append(time.perf_counter() - start)
    return seconds


def total_inducing(solar: SolarGP) -> int:
    """Inducing inputs of SOLAR-GP's local models and its base model together."""
    return int(solar.base_model.Z.shape[0] + sum(model.Z.shape[0] for model in solar.local_models))


def _run_stream_solar(scenario: ScenarioConfig, seed: int, settings: Mapping[str, Any]) -> dict:
    batches = stream_batches(scenario.stream, seed)
    X_test, F_test = stream_test_set(scenario.stream, seed)
    solar = build_model(_solar_config(scenario, settings), seed)
    seconds = learn_stream(solar, batches)
    return {
        SOLAR: {
            **_stream_figures(solar, solar.predict, X_test, F_test, seconds),
            "num_inducing": total_inducing(solar),
        },
        BASE: {
            **_stream_figures(None, solar.predict_base, X_test, F_test, []),
            "num_inducing": int(solar.base_model.Z.shape[0]),
        },
    }


def _run_stream_single(scenario: ScenarioConfig, seed: int, config: ModelConfig) -> dict:
    batches = stream_batches(scenario.stream, seed)
    X_test, F_test = stream_test_set(scenario.stream, seed)
    model = build_model(config, seed)
    seconds = learn_stream(model, batches)
    figures = _stream_figures(model, model.predict, X_test, F_test, seconds)
    return {**figures, "num_inducing": config.params["num_inducing"]}


# ----------------------------------------------------------------------------------------------- teleop


def _teleop_figures(result, num_inducing: int) -> dict:
    """A teleop method's figures: frozen-pass RMSE (the accuracy), first and last training pass."""
    summary = result.summary()
    return {
        "rmse": summary["frozen_rmse"],
        "relative_rmse": float("nan"),
        "first_pass_rmse": summary["first_pass_rmse"],
        "last_train_pass_rmse": summary["last_train_pass_rmse"],
        **_update_figures(result.update_seconds),
        "num_models": summary["num_models"],
        "num_inducing": int(num_inducing),
    }


def _frozen_pass_rmse(predict, scenario: ScenarioConfig) -> float:
    """RMSE of a frozen pass predicted by ``predict`` (unfiltered, as the loop's own frozen pass)."""
    task = scenario.teleop
    if task.loop.lowpass_coefficient is not None:
        raise ValueError(f"{scenario.name}: the base-alone frozen pass needs loop.lowpass_coefficient null")
    robot = build_robot(task.robot)
    waypoints = build_waypoints(task.trajectory, robot.fk(np.asarray(task.q0, dtype=float)[np.newaxis, :])[0])
    q = robot.clip(AngleEncoder(robot.num_joints).decode(predict(waypoints)[0]))
    return rmse(tracking_errors(waypoints, robot.fk(q)))


def _run_teleop_solar(scenario: ScenarioConfig, seed: int, settings: Mapping[str, Any]) -> dict:
    case = scenario.teleop.case(scenario.name, _solar_config(scenario, settings))
    solar = build_model(case.model, seed)
    result = run_case(case, seed, regressor=solar)
    base = solar.base_model
    return {
        SOLAR: _teleop_figures(result, total_inducing(solar)),
        BASE: {
            "rmse": _frozen_pass_rmse(solar.predict_base, scenario),
            "relative_rmse": float("nan"),
            **_update_figures([]),
            "num_models": 1,
            "num_inducing": int(base.Z.shape[0]),
        },
    }


def _run_teleop_single(scenario: ScenarioConfig, seed: int, config: ModelConfig) -> dict:
    result = run_case(scenario.teleop.case(scenario.name, config), seed)
    return _teleop_figures(result, config.params["num_inducing"])


# ------------------------------------------------------------------------------------------ the models


def _solar_config(scenario: ScenarioConfig, settings: Mapping[str, Any]) -> ModelConfig:
    """SOLAR-GP at its defaults, the scenario's own arguments and then ``settings`` on top."""
    return ModelConfig("solar", {"num_inducing": scenario.num_inducing, **scenario.solar, **settings})


def _single_config(scenario: ScenarioConfig, method: str, num_inducing: int) -> ModelConfig:
    """A single-model method of :data:`SINGLE_MODELS` with ``num_inducing`` inducing inputs."""
    return ModelConfig(SINGLE_MODELS[method][1], {**scenario.baseline, "num_inducing": num_inducing})


# ----------------------------------------------------------------------------------------- stored runs


@dataclass(frozen=True)
class ScenarioRun(StoredRun):
    """One job of the suite on one scenario and seed: SOLAR-GP at ``settings`` (with its base model
    alone), or a single-model method of :data:`SINGLE_MODELS` with ``num_inducing`` inducing inputs."""

    scenario: ScenarioConfig
    method: str  # "solar" or a key of SINGLE_MODELS
    seed: int
    settings: Mapping[str, Any] = field(default_factory=dict)
    label: str = "solar"
    num_inducing: int | None = None  # single models; None: the scenario's M

    def key(self) -> tuple[str, str, int]:
        return self.scenario.name, self.label, self.seed

    def configs(self) -> dict:
        if self.method == "solar":
            model = {"method": "solar", "settings": dict(self.settings)}
        else:
            model = {"method": self.method, "num_inducing": self._single_inducing()}
        return json.loads(json.dumps({"config": to_mapping(self.scenario), "model_config": model}))

    def _single_inducing(self) -> int:
        return self.scenario.num_inducing if self.num_inducing is None else self.num_inducing

    def execute(self) -> dict:
        scenario, seed = self.scenario, self.seed
        stream = scenario.kind == "stream"
        if self.method == "solar":
            run = _run_stream_solar if stream else _run_teleop_solar
            methods = run(scenario, seed, self.settings)
        else:
            run = _run_stream_single if stream else _run_teleop_single
            config = _single_config(scenario, self.method, self._single_inducing())
            methods = {SINGLE_MODELS[self.method][0]: run(scenario, seed, config)}
        return {
            "case": scenario.name,
            "model": self.label,
            "seed": seed,
            "regime": scenario.regime,
            "kind": scenario.kind,
            "output_scale": scenario.stream.output_scale if stream else 1.0,
            "methods": methods,
            **self.configs(),
        }


def scenario_runs(
    scenarios: Sequence[ScenarioConfig],
    *,
    settings: Mapping[str, Any] | None = None,
    label: str | None = None,
    seeds: Sequence[int] | None = None,
) -> list[ScenarioRun]:
    """The first jobs of ``scenarios``: SOLAR-GP at ``settings`` and each comparator, over ``seeds``
    (default: each scenario's). The comparators do not depend on ``settings`` and are stored once; the
    SSGP of SOLAR-GP's total M comes after, from :func:`total_chain_runs`."""
    settings = dict(settings or {})
    label = label or setting_label("solar", settings)
    if label in COMPARATORS or label.startswith("ssgp_total"):
        raise ValueError(f"label {label!r} is a comparator's; choose another")
    runs = []
    for scenario in scenarios:
        for seed in scenario.seeds if seeds is None else seeds:
            runs.append(ScenarioRun(scenario, "solar", seed, settings, label))
            runs += [ScenarioRun(scenario, name, seed, label=name) for name in scenario.comparators]
    return runs


def total_chain_runs(runs: Sequence[ScenarioRun], records: Sequence[dict]) -> list[ScenarioRun]:
    """For each SOLAR-GP run of ``runs`` and its record, the SSGP holding SOLAR-GP's total inducing count
    (labelled ``ssgp_total_M<count>``: settings that end with the same count share one run)."""
    chains = {}
    for run, record in zip(runs, records):
        if run.method == "solar":
            total = int(record["methods"][SOLAR]["num_inducing"])
            chain = ScenarioRun(
                run.scenario, "ssgp_total", run.seed, label=f"ssgp_total_M{total}", num_inducing=total
            )
            chains[chain.key()] = chain
    return list(chains.values())


# --------------------------------------------------------------------------------------------- results


@dataclass(frozen=True)
class MethodResult:
    """One method's figures on one scenario and seed.

    :param label: the SOLAR-GP setting a figure belongs to (SOLAR-GP, base alone, SSGP (total M)), or
        the comparator's run (``ssgp``, ``sgpr``), whose figures serve every setting.
    :param rmse: the accuracy: test-set RMSE (streams) or frozen-pass RMSE [m] (teleop).
    :param relative_rmse: RMSE / std of the test outputs (streams; NaN for teleop).
    """

    scenario: str
    regime: str
    kind: str
    label: str
    method: str
    seed: int
    rmse: float
    relative_rmse: float
    median_update_seconds: float
    p95_update_seconds: float
    num_models: int
    num_inducing: int
    first_pass_rmse: float = float("nan")
    last_train_pass_rmse: float = float("nan")
    output_scale: float = 1.0


@dataclass(frozen=True)
class MethodSummary:
    """A method's figures on one scenario, over seeds: means (and the accuracy's spread)."""

    method: str
    seeds: int
    rmse: float
    rmse_std: float
    worst_to_median: float  # the largest seed's RMSE / the median over seeds
    relative_rmse: float
    median_update_seconds: float
    p95_update_seconds: float
    num_models: float
    num_inducing: float
    first_pass_rmse: float
    last_train_pass_rmse: float


@dataclass(frozen=True)
class ScenarioTargets:
    """The issue's targets on one scenario for one SOLAR-GP setting (NaN where one does not apply).

    :param vs_base: the worst seed's SOLAR-GP / base-alone RMSE.
    :param vs_ssgp: the worst seed's SOLAR-GP / SSGP (M) RMSE.
    :param collapse: SOLAR-GP's worst seed / median over seeds.
    :param frozen_vs_last: the worst seed's frozen / last training pass RMSE (teleop).
    :param passes_trend: mean over seeds of the last training pass / of the first (teleop, 2+ passes).
    :param scale_deviation: the worst seed's |relative RMSE / the unit-scale scenario's - 1| (output-scale
        regime).
    :param accuracy_vs_total: geometric mean over seeds of SOLAR-GP / SSGP (total M) RMSE.
    :param speed_vs_total: geometric mean over seeds of SSGP (total M) / SOLAR-GP median update time.
    """

    scenario: str
    regime: str
    seeds: int
    vs_base: float
    vs_ssgp: float
    collapse: float
    frozen_vs_last: float
    passes_trend: float
    scale_deviation: float
    accuracy_vs_total: float
    speed_vs_total: float

    def checks(self) -> dict[str, bool | None]:
        """Each target met (True), missed (False) or not applicable here (None)."""

        def floor(value: float, limit: float) -> bool | None:
            return None if np.isnan(value) else bool(value <= limit)

        aim = None
        if self.regime in AIM_REGIMES and not np.isnan(self.accuracy_vs_total):
            aim = bool(
                self.accuracy_vs_total <= AIM_ACCURACY_RATIO and self.speed_vs_total >= AIM_SPEED_RATIO
            )
        return {
            "vs base": floor(self.vs_base, 1 + WITHIN),
            "vs SSGP (M)": floor(self.vs_ssgp, 1 + WITHIN),
            "no collapse": floor(self.collapse, COLLAPSE_RATIO),
            "frozen <= last": floor(self.frozen_vs_last, 1.0),
            "passes improve": floor(self.passes_trend, 1.0),
            "output scale": floor(self.scale_deviation, SCALE_TOLERANCE),
            "aim vs total M": aim,
        }


@dataclass(frozen=True)
class ScenarioResults:
    """Every method's figures on every scenario and seed of a store, for one or more SOLAR-GP settings."""

    results: tuple[MethodResult, ...]

    @classmethod
    def from_records(cls, records: Sequence[dict]) -> ScenarioResults:
        """The results of the suite's stored records (other records of the store are left out)."""
        results = []
        for record in records:
            if "methods" not in record:
                continue
            for method, figures in record["methods"].items():
                results.append(
                    MethodResult(
                        scenario=record["case"],
                        regime=record["regime"],
                        kind=record["kind"],
                        label=record["model"],
                        method=method,
                        seed=record["seed"],
                        output_scale=record["output_scale"],
                        **figures,
                    )
                )
        return cls(tuple(results))

    @property
    def labels(self) -> list[str]:
        """The SOLAR-GP settings held, in order of appearance."""
        return list(dict.fromkeys(r.label for r in self.results if r.method == SOLAR))

    @property
    def scenarios(self) -> list[str]:
        """The scenarios held, in order of appearance."""
        return list(dict.fromkeys(r.scenario for r in self.results))

    def of(self, scenario: str, label: str) -> dict[str, list[MethodResult]]:
        """``{method: [result per seed, by seed]}`` for SOLAR-GP at ``label`` on ``scenario``, the
        settings-independent comparators included."""
        mine = [r for r in self.results if r.scenario == scenario]
        totals = {(r.seed, r.num_inducing) for r in mine if r.label == label and r.method == SOLAR}

        def belongs(result: MethodResult) -> bool:
            if result.method == SSGP_TOTAL:
                return (result.seed, result.num_inducing) in totals
            return result.label == label or result.label in COMPARATORS

        table: dict[str, list[MethodResult]] = {}
        for result in sorted(filter(belongs, mine), key=lambda r: (METHODS.index(r.method), r.seed)):
            table.setdefault(result.method, []).append(result)
        return table

    def summary(self, scenario: str, label: str) -> list[MethodSummary]:
        """Each method's :class:`MethodSummary` on ``scenario`` for SOLAR-GP at ``label``."""
        return [_summarise(method, results) for method, results in self.of(scenario, label).items()]

    def targets(self, label: str) -> list[ScenarioTargets]:
        """The :class:`ScenarioTargets` of every scenario holding SOLAR-GP at ``label``."""
        unit_scale = self._unit_scale_relative_rmse(label)
        targets = []
        for scenario in self.scenarios:
            table = self.of(scenario, label)
            if SOLAR in table:
                targets.append(_targets(scenario, table, unit_scale))
        return targets

    def _unit_scale_relative_rmse(self, label: str) -> dict[int, float]:
        """Seed -> SOLAR-GP's relative RMSE on the output-scale scenario of scale 1."""
        return {
            r.seed: r.relative_rmse
            for r in self.results
            if r.label == label and r.method == SOLAR and r.regime == "output_scale" and r.output_scale == 1.0
        }


def _summarise(method: str, results: list[MethodResult]) -> MethodSummary:
    errors = np.array([r.rmse for r in results])

    def mean(name: str) -> float:
        return float(np.mean([getattr(r, name) for r in results]))

    return MethodSummary(
        method=method,
        seeds=len(results),
        rmse=float(np.mean(errors)),
        rmse_std=float(np.std(errors)),
        worst_to_median=float(errors.max() / np.median(errors)),
        relative_rmse=mean("relative_rmse"),
        median_update_seconds=mean("median_update_seconds"),
        p95_update_seconds=mean("p95_update_seconds"),
        num_models=mean("num_models"),
        num_inducing=mean("num_inducing"),
        first_pass_rmse=mean("first_pass_rmse"),
        last_train_pass_rmse=mean("last_train_pass_rmse"),
    )


def _targets(
    scenario: str, table: dict[str, list[MethodResult]], unit_scale: dict[int, float]
) -> ScenarioTargets:
    solar = {r.seed: r for r in table[SOLAR]}
    nan = float("nan")

    def worst_ratio(method: str) -> float:
        other = {r.seed: r.rmse for r in table.get(method, [])}
        ratios = [solar[seed].rmse / other[seed] for seed in solar if seed in other]
        return float(max(ratios)) if ratios else nan

    errors = np.array([r.rmse for r in solar.values()])
    first = solar[next(iter(solar))]
    teleop = first.kind == "teleop"
    frozen_vs_last = max(r.rmse / r.last_train_pass_rmse for r in solar.values()) if teleop else nan
    passes_trend = nan
    if teleop and any(r.first_pass_rmse != r.last_train_pass_rmse for r in solar.values()):
        passes_trend = float(
            np.mean([r.last_train_pass_rmse for r in solar.values()])
            / np.mean([r.first_pass_rmse for r in solar.values()])
        )
    scale_deviation = nan
    if first.regime == "output_scale":
        deviations = [abs(r.relative_rmse / unit_scale[s] - 1) for s, r in solar.items() if s in unit_scale]
        scale_deviation = float(max(deviations)) if deviations else nan
    totals = {r.seed: r for r in table.get(SSGP_TOTAL, [])}
    common = [seed for seed in solar if seed in totals]
    accuracy_vs_total = speed_vs_total = nan
    if common:
        accuracy_vs_total = _geometric_mean([solar[s].rmse / totals[s].rmse for s in common])
        speed_vs_total = _geometric_mean(
            [totals[s].median_update_seconds / solar[s].median_update_seconds for s in common]
        )
    return ScenarioTargets(
        scenario=scenario,
        regime=first.regime,
        seeds=len(solar),
        vs_base=worst_ratio(BASE),
        vs_ssgp=worst_ratio(SSGP),
        collapse=float(errors.max() / np.median(errors)),
        frozen_vs_last=float(frozen_vs_last),
        passes_trend=passes_trend,
        scale_deviation=scale_deviation,
        accuracy_vs_total=accuracy_vs_total,
        speed_vs_total=speed_vs_total,
    )


def _geometric_mean(values: Sequence[float]) -> float:
    return float(np.exp(np.mean(np.log(values))))


def run_scenarios(
    names: Sequence[str] | None = None,
    *,
    settings: Mapping[str, Any] | None = None,
    label: str | None = None,
    seeds: Sequence[int] | None = None,
    quick: bool = False,
    out: str | Path = Path("results") / "scenarios",
    n_jobs: int = 1,
    scheduler: str | None = None,
    force: bool = False,
    progress: bool = False,
    directory: str | Path = SCENARIO_DIR,
    total: bool = True,
) -> ScenarioResults:
    """Run the scenarios ``names`` (default: all of ``directory``) with SOLAR-GP at ``settings``.

    What is stored in ``out`` with the same configs is not run again (every setting's SOLAR-GP runs and
    the comparators live side by side in one store); the result holds this call's runs only.

    :param settings: SolarGP keyword arguments on top of the scenario's (the candidate defaults).
    :param label: the setting's name in the store; by default ``solar[key=value,...]``
        (:func:`~solar_gp.experiment.sweep.setting_label`).
    :param seeds: seeds for every scenario (default: each scenario's).
    :param quick: run each scenario's :func:`quick_form`.
    :param n_jobs: local processes (joblib); ignored with ``scheduler``, a Dask scheduler's address.
    :param total: also run, after SOLAR-GP, one streaming SGP of its total inducing count per run (by far
        the costliest run where SOLAR-GP holds hundreds of inducing inputs); False leaves it out.
    """
    scenarios = load_scenarios(names, directory)
    if quick:
        scenarios = [quick_form(scenario) for scenario in scenarios]
    options = {"n_jobs": n_jobs, "force": force, "scheduler": scheduler, "progress": progress}
    runs = scenario_runs(scenarios, settings=settings, label=label, seeds=seeds)
    records = execute_all(runs, Path(out), **options)
    if total:
        records += execute_all(total_chain_runs(runs, records), Path(out), **options)
    return ScenarioResults.from_records(records)


def load_scenario_results(out: str | Path) -> ScenarioResults:
    """Every scenario result stored in ``out`` (all settings)."""
    return ScenarioResults.from_records(load_records(Path(out), ScenarioRun))
