"""One teleoperation experiment from its config: robot, path, model, loop -> :class:`TeleopResult`.

:func:`run_case` turns a :class:`~solar_gp.experiment.config.TeleopConfig` (the YAML schema of
``configs/``, defined in :mod:`.config`) into library objects with plain keyword arguments and runs the
sequential loop or the parallel runtime.
"""

from __future__ import annotations

import inspect
import logging
from dataclasses import replace
from typing import Any

import numpy as np

from ..robots import PlanarArm, baxter_left_arm, spatial_arm
from ..robots.trajectories import TRAJECTORIES, make_trajectory
from ..teleop import TeleopResult, UpdateBudget, run_parallel_teleop, run_teleop
from ..teleop.loop import Checkpoint, LoopState
from .config import (
    MODELS,
    LoopConfig,
    ModelConfig,
    PaperFigures,
    RobotConfig,
    TeleopConfig,
    TrajectoryConfig,
)

__all__ = [
    "MODELS",
    "LoopConfig",
    "ModelConfig",
    "PaperFigures",
    "RobotConfig",
    "TeleopConfig",
    "TrajectoryConfig",
    "build_model",
    "build_robot",
    "build_waypoints",
    "case_waypoints",
    "run_case",
    "run_options",
    "train_case",
    "update_budget",
    "shrunk",
]

logger = logging.getLogger(__name__)

W_GEN_WARNING = 0.999
"""A w_gen at or above this opens a local model for nearly every pair: :func:`build_model` warns."""


def build_robot(config: RobotConfig):
    """The arm of ``config``."""
    if config.kind == "planar":
        return PlanarArm(config.link_lengths)
    if config.kind == "spatial":
        return spatial_arm(config.num_links, config.reach)
    return baxter_left_arm(config.active_joints)


def build_waypoints(config: TrajectoryConfig, start: np.ndarray) -> np.ndarray:
    """[P, d] waypoints of the path, centered at ``start + center_offset``.

    A shape placed by a center (circle, pentagon, ...) is centered there, with ``num_points`` waypoints;
    ``setpoints``' ``goals`` [K, d] are offsets from there (its own ``steps_per_goal`` sets the length).
    """
    offset = np.asarray(config.center_offset, dtype=float)
    if offset.shape != start.shape:
        raise ValueError(f"trajectory.center_offset must have {start.size} entries, got {offset.size}")
    center = start + offset
    if "center" not in inspect.signature(TRAJECTORIES[config.shape]).parameters:
        params = dict(config.params)
        goals = np.asarray(params.pop("goals", ()), dtype=float)
        if goals.ndim != 2 or goals.shape[1:] != start.shape:
            raise ValueError(
                f"trajectory.params.goals must be a list of {start.size}-D offsets, got {goals.tolist()}"
            )
        return make_trajectory(config.shape, goals=center + goals, **params)
    return make_trajectory(config.shape, center=center, num_points=config.num_points, **config.params)


def case_waypoints(config: TeleopConfig) -> np.ndarray:
    """[P, d] the waypoints of one pass of ``config``, placed relative to the start pose's hand."""
    robot = build_robot(config.robot)
    q0 = np.asarray(config.q0, dtype=float)
    if q0.shape != (robot.num_joints,):
        raise ValueError(f"q0 must have {robot.num_joints} entries for this robot, got {q0.size}")
    return build_waypoints(config.trajectory, robot.fk(q0[np.newaxis, :])[0])


def build_model(config: ModelConfig, seed: int):
    """A fresh, uninitialised model of ``config``, seeded where the class takes a seed.

    Logs a warning for a ``w_gen`` at or above :data:`W_GEN_WARNING`: nearly every pair would open a
    local model of its own.
    """
    params = dict(config.params)
    w_gen = params.get("w_gen")
    if isinstance(w_gen, (int, float)) and w_gen >= W_GEN_WARNING:
        logger.warning(
            "model %r: w_gen %g opens a new local model for nearly every pair (a pair joins a model only "
            "when its proximity w_k >= w_gen); values of 0.5-0.98 are usual",
            config.name,
            w_gen,
        )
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
    return train_case(config, seed, model, regressor=regressor)[0]


def train_case(
    config: TeleopConfig,
    seed: int,
    model: ModelConfig | None = None,
    *,
    regressor=None,
    checkpoint: Checkpoint | None = None,
    resume: tuple[LoopState, Any] | None = None,
) -> tuple[TeleopResult, Any]:
    """:func:`run_case`, and the model it trained: ``(result, model)``.

    :param regressor: as in :func:`run_case`.
    :param checkpoint: checkpoints to write (the sequential loop only).
    :param resume: ``(state, model)`` of a checkpoint of this case and seed to go on from.
    """
    robot = build_robot(config.robot)
    waypoints = case_waypoints(config)
    _warn_out_of_reach(config.name, robot, waypoints)
    np.random.seed(seed)
    loop = config.loop
    if resume is not None:
        model = resume[1]
    else:
        model = build_model(model or config.model, seed) if regressor is None else regressor
    options = run_options(config, seed)
    if loop.rate_hz is None:
        result = run_teleop(
            model,
            robot,
            waypoints,
            train_every=loop.train_every,
            use_snapshot=loop.use_snapshot,
            checkpoint=checkpoint,
            resume=None if resume is None else resume[0],
            **options,
        )
        return result, model
    if checkpoint is not None or resume is not None:
        raise ValueError(
            "checkpoints are written and resumed in the sequential loop only (loop.rate_hz: null)"
        )
    if not loop.use_snapshot:
        raise ValueError("loop.use_snapshot must be true with loop.rate_hz: the runtime predicts by snapshot")
    return run_parallel_teleop(
        model,
        robot,
        waypoints,
        rate_hz=loop.rate_hz,
        min_batch=loop.train_every,
        budget=update_budget(loop),
        max_restarts=loop.max_restarts,
        **options,
    )


def run_options(config: TeleopConfig, seed: int) -> dict[str, Any]:
    """The keyword arguments of :func:`~solar_gp.teleop.loop.prepare_run` (shared by both loops) for
    one run of ``config`` with ``seed``: the start pose, the seed of the loop's generator, and
    ``config.loop``'s initial pairs, passes, filter and sensor noise."""
    loop = config.loop
    return {
        "q0": np.asarray(config.q0, dtype=float),
        "rng": seed,
        "num_init": loop.num_init,
        "init_jitter_degrees": loop.init_jitter_degrees,
        "num_train_passes": loop.num_train_passes,
        "frozen_pass": loop.frozen_pass,
        "lowpass_coefficient": loop.lowpass_coefficient,
        "position_noise": loop.position_noise,
        "joint_noise_degrees": loop.joint_noise_degrees,
    }


def update_budget(loop: LoopConfig) -> UpdateBudget:
    """The :class:`~solar_gp.teleop.UpdateBudget` of the parallel runtime that ``loop`` sets."""
    return UpdateBudget(max_pairs=loop.max_batch, seconds=loop.update_budget)


def _warn_out_of_reach(name: str, robot, waypoints: np.ndarray) -> None:
    """Log a warning if some waypoints [P, d] lie beyond the arm's reach: no model can track them."""
    beyond = robot.beyond_reach(waypoints)
    if np.any(beyond):
        distance = np.linalg.norm(waypoints - robot.base_origin, axis=1).max()
        logger.warning(
            "case %r: %d of %d waypoints lie beyond the arm's reach of %.3f m (the farthest %.3f m from "
            "its base): no model can track them",
            name,
            int(beyond.sum()),
            waypoints.shape[0],
            robot.reach,
            distance,
        )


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
