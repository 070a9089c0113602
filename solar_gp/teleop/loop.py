"""The sequential teleoperation loop: Tester -> Predictor -> Generator -> Partitioner -> Trainer.

One process plays every node of the paper's Fig. 2 in turn (EXPERIMENTS.md, "The teleoperation loop";
the paper's sequential n-link experiments, Table I). The tester commands the next waypoint ``x_t``;
the predictor maps it to joint angles ``q_t``; the generator (a simulated arm) moves there, optionally
through a first-order low-pass filter, clipped to its joint limits, and its actual pose yields the
training pair ``(FK(q_t), encode(q_t))``, real experience even when the prediction was wrong; every
``train_every`` steps the trainer learns the buffered pairs. The tracking error is
``e_t = ||x_t - FK(q_t)||``.

The trajectory is run ``num_train_passes`` times while training, then once more with training
disabled (the frozen pass, which shows what the model learned). The robot carries on from where it is
between passes.

Any regressor with ``initialize(X, Y)``, ``update(X, Y)``, ``predict(X) -> (mean, var)`` and
``num_models`` runs in the loop: :class:`solar_gp.local.solar.SolarGP` and every class of
:mod:`solar_gp.baselines`. A model with ``snapshot()`` is, by default, predicted through its frozen
:class:`~solar_gp.local.snapshot.PredictorSnapshot`, refreshed after each update, as the parallel
runtime does.
"""

from __future__ import annotations

import logging
import numbers
import time
from dataclasses import dataclass

import numpy as np

from ..encoding import AngleEncoder
from ..metrics import rmse, tracking_errors
from ..robots.kinematics import Arm
from ..validation import as_count, as_matrix

__all__ = ["TeleopResult", "run_teleop"]

logger = logging.getLogger(__name__)

UPDATE_ERRORS = (np.linalg.LinAlgError, ValueError)
"""Exceptions of ``model.update`` the loop survives: the pairs stay buffered for the next update."""


@dataclass(frozen=True)
class TeleopResult:
    """Everything one teleoperation run measured; T steps over all passes, U successful updates.

    :param targets: [T, d] commanded positions x_t.
    :param reached: [T, d] positions reached, FK(q_t).
    :param errors: [T] tracking errors ``||x_t - FK(q_t)||`` [m].
    :param joint_commands: [T, n] joint angles sent to the robot, q_t [rad] (filtered and clipped).
    :param pass_index: [T] the pass of each step, 0-based; the frozen pass, if any, is the last.
    :param num_models: [T] the model's ``num_models`` after each step (after that step's update).
    :param predict_seconds: [T] duration of each step's predict call.
    :param update_steps: [U] the step after which each successful update ran.
    :param update_seconds: [U] duration of each successful ``model.update`` call.
    :param failed_update_steps: the steps whose update raised (their pairs were kept and retried).
    :param new_model_steps: the steps whose update increased ``num_models``.
    :param num_train_passes: passes run with training.
    :param frozen_pass: whether the last pass ran with training disabled.
    :param inducing_inputs: at the end of the run, the inducing inputs [M_k, d] of each local model
        (or the model's single set); empty when the model exposes none.
    """

    targets: np.ndarray
    reached: np.ndarray
    errors: np.ndarray
    joint_commands: np.ndarray
    pass_index: np.ndarray
    num_models: np.ndarray
    predict_seconds: np.ndarray
    update_steps: np.ndarray
    update_seconds: np.ndarray
    failed_update_steps: np.ndarray
    new_model_steps: np.ndarray
    num_train_passes: int
    frozen_pass: bool
    inducing_inputs: tuple[np.ndarray, ...] = ()

    @property
    def num_passes(self) -> int:
        """Number of passes over the trajectory, the frozen one included."""
        return self.num_train_passes + int(self.frozen_pass)

    @property
    def pass_rmse(self) -> np.ndarray:
        """[num_passes] RMSE of the tracking error of each pass [m]."""
        return np.array([rmse(self.errors[self.pass_index == p]) for p in range(self.num_passes)])

    def summary(self) -> dict[str, float | int]:
        """The figures a results table reports (NaN where a figure does not apply to this run).

        :returns: ``first_pass_rmse``, ``last_train_pass_rmse``, ``frozen_rmse``, ``max_error`` [m];
            ``num_models`` at the end, ``num_updates``, ``num_failed_updates``;
            ``median_predict_seconds``, ``median_update_seconds`` (over the run) and
            ``last_train_pass_update_seconds`` (the median over the last training pass, where the
            models have seen the most data).
        """
        pass_rmse = self.pass_rmse
        last_pass = self.pass_index[self.update_steps] == self.num_train_passes - 1
        return {
            "first_pass_rmse": float(pass_rmse[0]),
            "last_train_pass_rmse": float(pass_rmse[self.num_train_passes - 1])
            if self.num_train_passes
            else float("nan"),
            "frozen_rmse": float(pass_rmse[-1]) if self.frozen_pass else float("nan"),
            "max_error": float(self.errors.max()),
            "num_models": int(self.num_models[-1]),
            "num_updates": int(self.update_steps.size),
            "num_failed_updates": int(self.failed_update_steps.size),
            "median_predict_seconds": float(np.median(self.predict_seconds)),
            "median_update_seconds": _median(self.update_seconds),
            "last_train_pass_update_seconds": _median(self.update_seconds[last_pass]),
        }


def _median(values: np.ndarray) -> float:
    """The median of ``values``, NaN when there are none."""
    return float(np.median(values)) if values.size else float("nan")


def run_teleop(
    model,
    robot: Arm,
    waypoints,
    *,
    q0,
    num_init: int = 25,
    init_jitter_degrees: float = 3.0,
    train_every: int = 10,
    num_train_passes: int = 3,
    frozen_pass: bool = True,
    lowpass_coefficient: float | None = None,
    use_snapshot: bool = True,
    position_noise: float = 0.0,
    joint_noise_degrees: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> TeleopResult:
    """Learn the inverse kinematics of ``robot`` online while it tracks ``waypoints``.

    :param model: an uninitialised streaming regressor (``initialize``, ``update``, ``predict``,
        ``num_models``); it learns x -> [sin q, cos q] and is left trained.
    :param robot: the simulated arm, with n joints and a d-dimensional workspace.
    :param waypoints: [P, d] the commanded path; one pass runs it once.
    :param q0: [n] start pose [rad], within the joint limits; the initial pairs are jittered about it
        and the robot starts there.
    :param num_init: N_init, initial pairs (paper §III-1).
    :param init_jitter_degrees: half-width of the uniform initial jitter per joint [deg].
    :param train_every: update the model after every this many training steps; any pairs still
        buffered at the end of the last training pass are learned then.
    :param num_train_passes: passes with training (0 for none).
    :param frozen_pass: add one pass with training disabled.
    :param lowpass_coefficient: a in (0, 1] of the first-order joint-command filter
        ``q_cmd = q_prev + a (q_t - q_prev)``, in joint space from the previous command (q0 at first);
        None sends predictions unfiltered (as a = 1).
    :param use_snapshot: predict through ``model.snapshot()`` when the model has one.
    :param position_noise: standard deviation of the Gaussian noise on each recorded position
        coordinate [m]: the pair learned is ``FK(q_t) + N(0, position_noise^2 I)``.
    :param joint_noise_degrees: standard deviation of the Gaussian noise on each recorded joint angle
        [deg]: the pair learned encodes ``q_t + N(0, joint_noise^2 I)``. The tracking error always uses
        the true pose ``FK(q_t)``.
    :param rng: numpy Generator or seed for the initial jitter, then the sensor noise.
    :returns: the run's :class:`TeleopResult`.
    """
    waypoints, q0 = _check_run(
        model,
        robot,
        waypoints,
        q0,
        num_init,
        init_jitter_degrees,
        num_train_passes,
        frozen_pass,
        lowpass_coefficient,
        position_noise,
        joint_noise_degrees,
        rng,
    )
    as_count(train_every, "train_every", minimum=1)
    _check_flag(use_snapshot, "use_snapshot")

    rng = np.random.default_rng(rng)
    encoder = _initialize(model, robot, q0, num_init, init_jitter_degrees, rng)
    sense = _Sensor(robot, encoder, position_noise, joint_noise_degrees, rng)

    trainer = _Trainer(model, use_snapshot and hasattr(model, "snapshot"))
    num_passes = num_train_passes + int(frozen_pass)
    num_steps = num_passes * waypoints.shape[0]
    joint_commands = np.empty((num_steps, robot.num_joints))
    predict_seconds = np.empty(num_steps)
    num_models = np.empty(num_steps, dtype=int)
    q_current = q0
    step = 0
    for pass_number in range(num_passes):
        training = pass_number < num_train_passes
        for x in waypoints:
            q_current, predict_seconds[step] = _joint_command(
                trainer.predictor, encoder, robot, x, q_current, lowpass_coefficient
            )
            joint_commands[step] = q_current
            if training:
                trainer.record(*sense(q_current))
                if trainer.num_recorded % train_every == 0:
                    trainer.update(step)
            num_models[step] = model.num_models
            step += 1
        if pass_number == num_train_passes - 1 and trainer.num_buffered:
            trainer.update(step - 1)
            num_models[step - 1] = model.num_models

    result = _result(
        model,
        robot,
        waypoints,
        joint_commands,
        num_models,
        predict_seconds,
        (trainer.update_steps, trainer.update_seconds, trainer.failed_update_steps, trainer.new_model_steps),
        num_train_passes,
        frozen_pass,
    )
    logger.info(
        "teleoperation done: pass RMSE %s m, %d model(s)",
        np.array2string(result.pass_rmse, precision=4),
        model.num_models,
    )
    return result


def _initialize(
    model, robot: Arm, q0: np.ndarray, num_init: int, degrees: float, rng: np.random.Generator
) -> AngleEncoder:
    """Initialise ``model`` on ``num_init`` poses jittered about q0; the encoder of its outputs."""
    encoder = AngleEncoder(robot.num_joints)
    q_init = robot.jitter(q0, num_init, degrees, rng)
    model.initialize(robot.fk(q_init), encoder.encode(q_init))
    logger.info("initialised %s on %d jittered pairs about q0", type(model).__name__, num_init)
    return encoder


def _result(
    model,
    robot: Arm,
    waypoints: np.ndarray,
    joint_commands: np.ndarray,
    num_models: np.ndarray,
    predict_seconds: np.ndarray,
    updates: tuple[list, list, list, list],
    num_train_passes: int,
    frozen_pass: bool,
) -> TeleopResult:
    """The :class:`TeleopResult` of a run; ``updates`` = (steps, seconds, failed steps, new-model steps)."""
    num_passes = num_train_passes + int(frozen_pass)
    reached = robot.fk(joint_commands)
    targets = np.tile(waypoints, (num_passes, 1))
    update_steps, update_seconds, failed_steps, new_model_steps = updates
    return TeleopResult(
        targets=targets,
        reached=reached,
        errors=tracking_errors(targets, reached),
        joint_commands=joint_commands,
        pass_index=np.repeat(np.arange(num_passes), waypoints.shape[0]),
        num_models=num_models,
        predict_seconds=predict_seconds,
        update_steps=np.array(update_steps, dtype=int),
        update_seconds=np.array(update_seconds, dtype=float),
        failed_update_steps=np.array(failed_steps, dtype=int),
        new_model_steps=np.array(new_model_steps, dtype=int),
        num_train_passes=int(num_train_passes),
        frozen_pass=bool(frozen_pass),
        inducing_inputs=_inducing_inputs(model),
    )


def _joint_command(
    predictor,
    encoder: AngleEncoder,
    robot: Arm,
    x: np.ndarray,
    q_previous: np.ndarray,
    lowpass_coefficient: float | None,
) -> tuple[np.ndarray, float]:
    """The joint angles [n] sent for the command x: [d] (predicted, decoded, filtered, clipped).

    :returns: the angles and the duration of the predict call [s].
    """
    start = time.perf_counter()
    mean, _ = predictor.predict(x[np.newaxis, :])
    seconds = time.perf_counter() - start
    q = encoder.decode(mean)[0]
    if lowpass_coefficient is not None:
        q = q_previous + lowpass_coefficient * (q - q_previous)
    return robot.clip(q), seconds


class _Sensor:
    """What the loop records of a pose: the training pair, with optional Gaussian sensor noise.

    :param position_noise: standard deviation of the noise on each position coordinate [m].
    :param joint_noise_degrees: standard deviation of the noise on each joint angle [deg].
    :param rng: the loop's generator; nothing is drawn when both deviations are zero.
    """

    def __init__(self, robot: Arm, encoder: AngleEncoder, position_noise, joint_noise_degrees, rng) -> None:
        self.robot, self.encoder, self.rng = robot, encoder, rng
        self.position_noise = float(position_noise)
        self.joint_noise = float(np.deg2rad(joint_noise_degrees))

    def __call__(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pair recorded at the true pose q: [n]: ``(x [1, d], encode(q) [1, R])``, both as sensed."""
        x = self.robot.fk(q[np.newaxis, :])
        if self.position_noise:
            x = x + self.position_noise * self.rng.standard_normal(x.shape)
        q = q[np.newaxis, :]
        if self.joint_noise:
            q = q + self.joint_noise * self.rng.standard_normal(q.shape)
        return x, self.encoder.encode(q)


class _Trainer:
    """The trainer side of the loop: the experience buffer, updates that survive failure, the predictor.

    :param model: an initialised streaming regressor.
    :param use_snapshot: predict through ``model.snapshot()``, rebuilt after every successful update.
    """

    def __init__(self, model, use_snapshot: bool) -> None:
        self.model = model
        self.use_snapshot = use_snapshot
        self.predictor = model.snapshot() if use_snapshot else model
        self.num_recorded = 0
        self._inputs: list[np.ndarray] = []
        self._outputs: list[np.ndarray] = []
        self.update_steps: list[int] = []
        self.update_seconds: list[float] = []
        self.failed_update_steps: list[int] = []
        self.new_model_steps: list[int] = []

    @property
    def num_buffered(self) -> int:
        """Pairs recorded and not yet learned."""
        return len(self._inputs)

    def record(self, x: np.ndarray, y: np.ndarray) -> None:
        """Buffer one pair, x: [1, d], y: [1, R]."""
        self._inputs.append(x)
        self._outputs.append(y)
        self.num_recorded += 1

    def update(self, step: int) -> None:
        """Learn the buffered pairs; if the model raises, log it and keep them for the next update."""
        num_models_before = self.model.num_models
        start = time.perf_counter()
        try:
            self.model.update(np.vstack(self._inputs), np.vstack(self._outputs))
        except UPDATE_ERRORS as err:
            self.failed_update_steps.append(step)
            logger.warning(
                "update at step %d failed (%s: %s); keeping its %d pair(s) for the next update",
                step,
                type(err).__name__,
                err,
                self.num_buffered,
            )
            return
        self.update_seconds.append(time.perf_counter() - start)
        self.update_steps.append(step)
        logger.debug(
            "update at step %d: %d pair(s) in %.3f s", step, self.num_buffered, self.update_seconds[-1]
        )
        self._inputs.clear()
        self._outputs.clear()
        if self.model.num_models > num_models_before:
            self.new_model_steps.append(step)
        if self.use_snapshot:
            self.predictor = self.model.snapshot()


def _inducing_inputs(model) -> tuple[np.ndarray, ...]:
    """Copies of the inducing inputs [M_k, d] of each local model, or of the model's (or its GPy model's)."""
    if hasattr(model, "local_models"):
        return tuple(np.array(local.Z, dtype=float) for local in model.local_models)
    for owner in (model, getattr(model, "model", None)):
        if hasattr(owner, "Z"):
            return (np.array(owner.Z, dtype=float),)
    return ()


def _check_interface(model, robot) -> None:
    missing = [
        name for name in ("initialize", "update", "predict") if not callable(getattr(model, name, None))
    ]
    if missing:
        raise TypeError(f"model must be a streaming regressor; {type(model).__name__} lacks {missing}")
    if not isinstance(robot, Arm):
        raise TypeError(f"robot must be a solar_gp.robots.Arm, got {type(robot).__name__}")


def _check_start_pose(q0, robot: Arm) -> np.ndarray:
    try:
        q0 = np.array(q0, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"q0 must be a numeric array: {err}") from None
    if q0.shape != (robot.num_joints,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 must be {robot.num_joints} finite joint angles, got {q0!r}")
    low, high = robot.joint_limits.T
    outside = np.flatnonzero((q0 < low) | (q0 > high))
    if outside.size:
        raise ValueError(f"q0 lies outside the joint limits at joint(s) {outside.tolist()}")
    return q0


def _check_run(
    model,
    robot,
    waypoints,
    q0,
    num_init,
    init_jitter_degrees,
    num_train_passes,
    frozen_pass,
    lowpass_coefficient,
    position_noise,
    joint_noise_degrees,
    rng,
) -> tuple[np.ndarray, np.ndarray]:
    """Check what every teleoperation loop takes, raising an error that names the first bad argument.

    :returns: ``(waypoints, q0)`` as arrays, [P, d] and [n].
    """
    _check_interface(model, robot)
    waypoints = as_matrix(waypoints, "waypoints", columns=robot.workspace_dim)
    q0 = _check_start_pose(q0, robot)
    as_count(num_init, "num_init", minimum=1)
    if not _is_real(init_jitter_degrees) or not 0 <= init_jitter_degrees < np.inf:
        raise ValueError(f"init_jitter_degrees must be finite and non-negative, got {init_jitter_degrees!r}")
    as_count(num_train_passes, "num_train_passes", minimum=0)
    _check_flag(frozen_pass, "frozen_pass")
    if num_train_passes == 0 and not frozen_pass:
        raise ValueError("num_train_passes is 0 and frozen_pass is False: there is no pass to run")
    if lowpass_coefficient is not None and not (
        _is_real(lowpass_coefficient) and 0.0 < lowpass_coefficient <= 1.0
    ):
        raise ValueError(f"lowpass_coefficient must lie in (0, 1] or be None, got {lowpass_coefficient!r}")
    for name, value in (("position_noise", position_noise), ("joint_noise_degrees", joint_noise_degrees)):
        if not _is_real(value) or not 0 <= value < np.inf:
            raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    is_seed = isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0
    if not (rng is None or is_seed or isinstance(rng, np.random.Generator)):
        raise ValueError(f"rng must be a numpy Generator, a non-negative integer seed or None, got {rng!r}")
    return waypoints, q0


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _check_flag(value, name: str) -> None:
    if type(value) not in (bool, np.bool_):
        raise ValueError(f"{name} must be True or False, got {value!r}")
