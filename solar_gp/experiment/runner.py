"""One teleoperation experiment from its config: robot, path, model, loop -> :class:`TeleopResult`.

The config classes here are the YAML schema of ``configs/`` (see :mod:`.config`); :func:`run_case`
turns one into library objects with plain keyword arguments and runs the sequential loop.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from .. import baselines
from ..local import SolarGP
from ..robots import PlanarArm, baxter_left_arm, spatial_arm
from ..robots.trajectories import make_trajectory
from ..teleop import TeleopResult, run_parallel_teleop, run_teleop

MODELS = {
    "solar": SolarGP,
    "streaming_sgp": baselines.StreamingSparseGP,
    "batch_sgpr": baselines.BatchSGPR,
    "exact_gp": baselines.ExactGP,
    "local_gpr": baselines.LocalGPR,
}
"""Model kinds a config may name, and the class each builds."""


@dataclass(frozen=True)
class RobotConfig:
    """The simulated arm: ``planar`` (link_lengths), ``spatial`` (num_links, reach) or ``baxter``."""

    kind: Literal["planar", "spatial", "baxter"] = "planar"
    link_lengths: tuple[float, ...] = (0.4, 0.35, 0.25)
    num_links: int = 3
    reach: float = 1.0
    active_joints: tuple[str, ...] = ("s0", "s1", "e1", "w1")


@dataclass(frozen=True)
class TrajectoryConfig:
    """The commanded path: a shape of :mod:`solar_gp.robots.trajectories` placed relative to FK(q0).

    ``centre_offset`` is the path centre minus the start pose's end-effector position; ``params`` are
    the shape's own arguments (radius, width, height, turns, normal, rotation, ...).
    """

    shape: str = "pentagon"
    num_points: int = 100
    centre_offset: tuple[float, ...] = (-0.2, 0.0)
    params: dict[str, Any] = field(default_factory=lambda: {"radius": 0.2})


@dataclass(frozen=True)
class ModelConfig:
    """A streaming regressor: ``kind`` names a class of :data:`MODELS`, ``params`` its keyword arguments."""

    kind: str = "solar"
    params: dict[str, Any] = field(
        default_factory=lambda: {"num_inducing": 25}
    )  # as configs/table1/pentagon.yaml
    label: str | None = None
    seeds: tuple[int, ...] | None = None  # None: the case's seeds

    @property
    def name(self) -> str:
        """How tables name this model."""
        return self.label or self.kind


@dataclass(frozen=True)
class LoopConfig:
    """Keyword arguments of :func:`solar_gp.teleop.run_teleop`, or of the parallel runtime.

    ``rate_hz`` None runs the sequential loop (an update every ``train_every`` steps); a rate runs
    :func:`solar_gp.teleop.run_parallel_teleop` at that command rate, its trainer learning at least
    ``train_every`` pairs per update (``use_snapshot`` must then be True). ``position_noise`` [m] and
    ``joint_noise_degrees`` [deg] are the standard deviations of the Gaussian sensor noise on the
    recorded pairs (finite, >= 0).
    """

    num_init: int = 30
    init_jitter_degrees: float = 5.0
    train_every: int = 10
    num_train_passes: int = 3
    frozen_pass: bool = True
    lowpass_coefficient: float | None = None
    use_snapshot: bool = True
    rate_hz: float | None = None
    position_noise: float = 0.0
    joint_noise_degrees: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position_noise", "joint_noise_degrees"):
            value = getattr(self, name)
            number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not number or not 0 <= value < float("inf"):
                raise ValueError(f"loop.{name} must be finite and non-negative, got {value!r}")


@dataclass(frozen=True)
class PaperFigures:
    """What the paper reports for a case (Table I), printed beside ours."""

    rmse: float | None = None
    num_models: int | None = None
    num_inducing: int | None = None


@dataclass(frozen=True)
class TeleopConfig:
    """One sequential teleoperation case; the defaults are the built-in default job (a planar pentagon)."""

    name: str = "pentagon"
    robot: RobotConfig = RobotConfig()
    q0: tuple[float, ...] = (0.3, 0.9, 0.9)
    trajectory: TrajectoryConfig = TrajectoryConfig()
    model: ModelConfig = ModelConfig()
    loop: LoopConfig = LoopConfig()
    seeds: tuple[int, ...] = (0, 1, 2)
    baselines: tuple[ModelConfig, ...] = ()
    paper: PaperFigures = PaperFigures()


def build_robot(config: RobotConfig):
    """The arm of ``config``."""
    if config.kind == "planar":
        return PlanarArm(config.link_lengths)
    if config.kind == "spatial":
        return spatial_arm(config.num_links, config.reach)
    return baxter_left_arm(config.active_joints)


def build_waypoints(config: TrajectoryConfig, start: np.ndarray) -> np.ndarray:
    """[P, d] waypoints of the path, centred at ``start + centre_offset``."""
    offset = np.asarray(config.centre_offset, dtype=float)
    if offset.shape != start.shape:
        raise ValueError(f"trajectory.centre_offset must have {start.size} entries, got {offset.size}")
    return make_trajectory(config.shape, centre=start + offset, num_points=config.num_points, **config.params)


def build_model(config: ModelConfig, seed: int):
    """A fresh, uninitialised model of ``config``, seeded where the class takes a seed."""
    if config.kind not in MODELS:
        raise ValueError(f"unknown model kind {config.kind!r}; valid kinds are {sorted(MODELS)}")
    params = dict(config.params)
    if "seed" in inspect.signature(MODELS[config.kind]).parameters:
        params.setdefault("seed", seed)
    try:
        return MODELS[config.kind](**params)
    except TypeError as err:
        raise ValueError(f"model {config.kind!r}: {err}") from None


def run_case(
    config: TeleopConfig, seed: int, model: ModelConfig | None = None, *, regressor=None
) -> TeleopResult:
    """Run one case with one seed, with the case's model or with ``model`` (e.g. a baseline); in the
    sequential loop, or in the parallel runtime when ``config.loop.rate_hz`` is set.

    :param regressor: an uninitialised model to run instead of building one from a config (the caller
        keeps it, trained, for what the result does not hold); ``model`` is then ignored.
    """
    robot = build_robot(config.robot)
    q0 = np.asarray(config.q0, dtype=float)
    if q0.shape != (robot.num_joints,):
        raise ValueError(f"q0 must have {robot.num_joints} entries for this robot, got {q0.size}")
    waypoints = build_waypoints(config.trajectory, robot.fk(q0[np.newaxis, :])[0])
    np.random.seed(seed)
    loop = config.loop
    model = build_model(model or config.model, seed) if regressor is None else regressor
    options = {
        "q0": q0,
        "rng": seed,
        "num_init": loop.num_init,
        "init_jitter_degrees": loop.init_jitter_degrees,
        "num_train_passes": loop.num_train_passes,
        "frozen_pass": loop.frozen_pass,
        "lowpass_coefficient": loop.lowpass_coefficient,
        "position_noise": loop.position_noise,
        "joint_noise_degrees": loop.joint_noise_degrees,
    }
    if loop.rate_hz is None:
        return run_teleop(
            model, robot, waypoints, train_every=loop.train_every, use_snapshot=loop.use_snapshot, **options
        )
    if not loop.use_snapshot:
        raise ValueError("loop.use_snapshot must be true with loop.rate_hz: the runtime predicts by snapshot")
    result, _ = run_parallel_teleop(
        model, robot, waypoints, rate_hz=loop.rate_hz, min_batch=loop.train_every, **options
    )
    return result


def shrunk(config: TeleopConfig, *, num_points: int = 30, max_iters: int = 30, num_train_passes: int = 2):
    """A small, fast version of a case (for tests and smoke runs): fewer waypoints, iterations, passes."""
    params = (
        {**config.model.params, "max_iters": max_iters}
        if config.model.kind == "solar"
        else config.model.params
    )
    return replace(
        config,
        trajectory=replace(config.trajectory, num_points=num_points),
        model=replace(config.model, params=params),
        loop=replace(config.loop, num_train_passes=num_train_passes),
        seeds=config.seeds[:1],
    )
