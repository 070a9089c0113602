"""The teleoperation loop: Tester -> Predictor -> Generator -> Partitioner -> Trainer.

One loop, :func:`teleoperate`, plays the nodes of the paper's Fig. 2 over any trainer of
:mod:`solar_gp.teleop.trainers` (see docs/runtime.md). The tester commands the next waypoint ``x_t``;
the predictor (the trainer's newest snapshot) maps it to joint angles ``q_t``; the generator (a
simulated arm) moves there, optionally through a first-order low-pass filter, clipped to its joint
limits, and its actual pose yields the training pair ``(FK(q_t), encode(q_t))`` (real experience even
when the prediction was wrong; optionally with sensor noise), which is submitted to the trainer. The
tracking error is ``e_t = ||x_t - FK(q_t)||`` on the true pose.

The trajectory is run ``num_train_passes`` times while training, then once more with training
disabled (the frozen pass, which shows what the model learned). The robot carries on from where it is
between passes. :func:`run_teleop` is the sequential loop of Table I (an in-process trainer, an update
every ``train_every`` steps); :func:`solar_gp.teleop.runtime.run_parallel_teleop` the same loop in
wall-clock time beside a trainer process (Fig. 5).

Any regressor with ``initialize(X, Y)``, ``update(X, Y)``, ``predict(X) -> (mean, var)`` and
``num_models`` runs in the loop: :class:`solar_gp.local.solar.SolarGP` and every class of
:mod:`solar_gp.baselines`. A model with ``snapshot()`` is, by default, predicted through its frozen
:class:`~solar_gp.local.snapshot.PredictorSnapshot`, refreshed after each update. An initialised
(trained) model is a valid start: the loop continues learning from it and skips the initial jitter.
"""

from __future__ import annotations

import logging
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..encoding import AngleEncoder
from ..metrics import rmse, tracking_errors
from ..robots.kinematics import Arm
from ..validation import as_count, as_matrix
from .trainers import InProcessTrainer, Restarts, TrainerError, UpdateReport

__all__ = [
    "Checkpoint",
    "LoopState",
    "Sensor",
    "TeleopResult",
    "TeleopSetup",
    "TrainerFault",
    "check_flag",
    "is_real",
    "joint_command",
    "prepare_run",
    "run_teleop",
    "teleoperate",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainerFault:
    """A trainer that died during a run.

    :param step: the step at which the fault was noticed.
    :param message: the :class:`~solar_gp.teleop.trainers.TrainerError`'s message (exit code or
        traceback).
    :param restarted: whether a new trainer was started from the last good model.
    """

    step: int
    message: str
    restarted: bool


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
    :param faults: every trainer fault of the run, in order, and whether a new trainer was started.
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
    faults: tuple[TrainerFault, ...] = ()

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

    def __repr__(self) -> str:
        passes = ", ".join(f"{rmse * 1e3:.2f}" for rmse in self.pass_rmse)
        frozen = " (last frozen)" if self.frozen_pass else ""
        return (
            f"{type(self).__name__}({self.errors.size} steps, {self.num_passes} passes, RMSE per pass "
            f"[mm] [{passes}]{frozen}, {self.num_models[-1] if self.num_models.size else 0} model(s), "
            f"{self.update_steps.size} updates, {self.failed_update_steps.size} failed)"
        )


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
    checkpoint: Checkpoint | None = None,
    resume: LoopState | None = None,
) -> TeleopResult:
    """Learn the inverse kinematics of ``robot`` online while it tracks ``waypoints``, sequentially.

    :param model: a streaming regressor (``initialize``, ``update``, ``predict``, ``num_models``); it
        learns x -> [sin q, cos q] and is left trained. Uninitialised, it is first initialised on
        ``num_init`` jittered pairs; initialised (``is_initialized``), it continues learning from what
        it knows and no initial pairs are drawn.
    :param robot: the simulated arm, with n joints and a d-dimensional workspace.
    :param waypoints: [P, d] the commanded path; one pass runs it once.
    :param q0: [n] start pose [rad], within the joint limits; the initial pairs are jittered about it
        and the robot starts there.
    :param num_init: N_init, initial pairs (paper §III-1).
    :param init_jitter_degrees: half-width of the uniform initial jitter per joint [deg].
    :param train_every: update the model after every this many training steps; any pairs still
        pending at the end of the last training pass are learned then.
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
    :param checkpoint: write the loop's state and the model every so many training steps.
    :param resume: go on from this checkpointed state; ``model`` is then the checkpoint's model and
        every other argument as in the run that wrote it. The resumed run's result and model equal an
        uninterrupted run's (timings apart).
    :returns: the run's :class:`TeleopResult`.
    """
    as_count(train_every, "train_every", minimum=1)
    check_flag(use_snapshot, "use_snapshot")
    setup = prepare_run(
        model,
        robot,
        waypoints,
        q0=q0,
        num_init=num_init,
        init_jitter_degrees=init_jitter_degrees,
        num_train_passes=num_train_passes,
        frozen_pass=frozen_pass,
        lowpass_coefficient=lowpass_coefficient,
        position_noise=position_noise,
        joint_noise_degrees=joint_noise_degrees,
        rng=rng,
    )
    trainer = InProcessTrainer(
        model,
        train_every=train_every,
        use_snapshot=use_snapshot and callable(getattr(model, "snapshot", None)),
    )
    result, _ = teleoperate(trainer, setup, checkpoint=checkpoint, resume=resume)
    return result


@dataclass(frozen=True)
class LoopState:
    """Where a sequential run stands after ``step`` training steps, every pair so far learned: what a
    checkpoint keeps beside the model (see docs/results.md).

    :param step: the training steps done, S.
    :param q: [n] the last joint command.
    :param joint_commands: [S, n], ``predict_seconds`` [S] and ``num_models`` [S] of the steps done.
    :param update_steps: the steps of the updates so far, and ``update_seconds`` their durations.
    :param failed_update_steps: the steps of the failed updates so far.
    :param new_model_steps: the steps of the updates that opened a model.
    :param model_count: the model's ``num_models`` now.
    :param rng_state: the state of the loop's generator (``bit_generator.state``).
    """

    step: int
    q: np.ndarray
    joint_commands: np.ndarray
    predict_seconds: np.ndarray
    num_models: np.ndarray
    update_steps: tuple[int, ...]
    update_seconds: tuple[float, ...]
    failed_update_steps: tuple[int, ...]
    new_model_steps: tuple[int, ...]
    model_count: int
    rng_state: dict


@dataclass(frozen=True)
class Checkpoint:
    """Checkpoints of a sequential run: after every ``every`` training steps (or the first step after
    them with no pair waiting to be learned), ``write(state, model)``.

    :param every: steps between checkpoints.
    :param write: stores a :class:`LoopState` and the model (atomically: a run may be killed any time).
    """

    every: int
    write: Callable[[LoopState, object], None]

    def __post_init__(self) -> None:
        as_count(self.every, "checkpoint every", minimum=1)


@dataclass(frozen=True)
class TeleopSetup:
    """A checked teleoperation run, its model initialised: everything :func:`teleoperate` needs but a
    trainer.

    :param robot: the arm.
    :param waypoints: [P, d] the commanded path.
    :param q0: [n] the start pose [rad].
    :param num_train_passes: passes with training.
    :param frozen_pass: whether one pass without training follows.
    :param lowpass_coefficient: the joint-command filter's coefficient, or None.
    :param encoder: the encoding of joint angles the model learns.
    :param sensor: what a pose records as a training pair.
    :param num_models: the model's ``num_models`` at the start.
    """

    robot: Arm
    waypoints: np.ndarray
    q0: np.ndarray
    num_train_passes: int
    frozen_pass: bool
    lowpass_coefficient: float | None
    encoder: AngleEncoder
    sensor: Sensor
    num_models: int

    @property
    def num_passes(self) -> int:
        """Passes over the path, the frozen one included."""
        return self.num_train_passes + int(self.frozen_pass)


def prepare_run(
    model,
    robot,
    waypoints,
    *,
    q0,
    num_init: int,
    init_jitter_degrees: float,
    num_train_passes: int,
    frozen_pass: bool,
    lowpass_coefficient: float | None,
    position_noise: float,
    joint_noise_degrees: float,
    rng,
) -> TeleopSetup:
    """Check what every teleoperation loop takes, then initialise ``model`` (unless it is trained).

    The arguments are those of :func:`run_teleop`. The generator made of ``rng`` draws the initial
    jitter (when the model is uninitialised), then the sensor noise.

    :raises ValueError: naming the first bad argument, before the model is touched.
    :raises TypeError: if ``model`` or ``robot`` is of the wrong kind.
    """
    _check_interface(model, robot)
    waypoints = as_matrix(waypoints, "waypoints", columns=robot.workspace_dim)
    q0 = _check_start_pose(q0, robot)
    as_count(num_init, "num_init", minimum=1)
    _check_non_negative(init_jitter_degrees, "init_jitter_degrees")
    as_count(num_train_passes, "num_train_passes", minimum=0)
    check_flag(frozen_pass, "frozen_pass")
    if num_train_passes == 0 and not frozen_pass:
        raise ValueError("num_train_passes is 0 and frozen_pass is False: there is no pass to run")
    if lowpass_coefficient is not None and not (
        is_real(lowpass_coefficient) and 0.0 < lowpass_coefficient <= 1.0
    ):
        raise ValueError(f"lowpass_coefficient must lie in (0, 1] or be None, got {lowpass_coefficient!r}")
    _check_non_negative(position_noise, "position_noise")
    _check_non_negative(joint_noise_degrees, "joint_noise_degrees")
    is_seed = isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0
    if not (rng is None or is_seed or isinstance(rng, np.random.Generator)):
        raise ValueError(f"rng must be a numpy Generator, a non-negative integer seed or None, got {rng!r}")
    encoder = AngleEncoder(robot.num_joints)
    rng = np.random.default_rng(rng)
    if getattr(model, "is_initialized", False):
        _check_trained(model, robot, encoder)
        logger.info(
            "continuing from a trained %s (%d model(s)): no initial pairs",
            type(model).__name__,
            model.num_models,
        )
    else:
        q_init = robot.jitter(q0, num_init, init_jitter_degrees, rng)
        model.initialize(robot.fk(q_init), encoder.encode(q_init))
        logger.info("initialised %s on %d jittered pairs about q0", type(model).__name__, num_init)
    return TeleopSetup(
        robot=robot,
        waypoints=waypoints,
        q0=q0,
        num_train_passes=int(num_train_passes),
        frozen_pass=bool(frozen_pass),
        lowpass_coefficient=lowpass_coefficient,
        encoder=encoder,
        sensor=Sensor(robot, encoder, position_noise, joint_noise_degrees, rng),
        num_models=model.num_models,
    )


def teleoperate(
    trainer,
    setup: TeleopSetup,
    *,
    period: float | None = None,
    max_restarts: int = 0,
    checkpoint: Checkpoint | None = None,
    resume: LoopState | None = None,
) -> tuple[TeleopResult, object]:
    """The one teleoperation loop: run ``setup``'s passes, learning through ``trainer``.

    Each training step predicts with ``trainer.snapshot()``, moves, and ``submit``s the pair recorded;
    after the training passes ``trainer.close()`` learns what is left and hands the model back, and
    the frozen pass runs on the trainer's final snapshot. An update's step is the step at which its
    report was first seen (for an in-process trainer, the step whose pair completed its batch).

    A :class:`~solar_gp.teleop.trainers.TrainerError` (the trainer died) is recorded as a
    :class:`TrainerFault`; while fewer than ``max_restarts`` faults have occurred, the trainer is
    restarted (``trainer.restart()``, from its last good model, the pairs not yet learned resent) and
    the step carries on with the last good snapshot; after that the error propagates.

    :param trainer: a trainer of :mod:`solar_gp.teleop.trainers` (``submit``, ``snapshot``, ``close``,
        ``reports``), holding the model ``setup`` was prepared with.
    :param setup: the run, from :func:`prepare_run`.
    :param period: seconds between commands (each pass paced from its start), or None to run as fast
        as the trainer allows.
    :param max_restarts: how many times a dead trainer is restarted.
    :param checkpoint: checkpoints to write during the training passes (a trainer with ``pending()``).
    :param resume: a checkpointed state to go on from (with a trainer of the checkpoint's model).
    :returns: ``(result, model)``: the :class:`TeleopResult` and the trained model.
    """
    waypoints, robot = setup.waypoints, setup.robot
    num_steps = setup.num_passes * waypoints.shape[0]
    joint_commands = np.empty((num_steps, robot.num_joints))
    predict_seconds = np.empty(num_steps)
    num_models = np.empty(num_steps, dtype=int)
    tally = _Tally(setup.num_models)
    faults = _Faults(trainer, max_restarts)
    q_current, first = setup.q0, 0
    num_train_steps = setup.num_train_passes * waypoints.shape[0]
    if resume is not None:
        q_current, first = _restore(
            resume, setup, num_train_steps, joint_commands, predict_seconds, num_models
        )
        tally.restore(resume)
    step = checkpointed = first
    with trainer:
        start = time.perf_counter()
        for step in range(first, num_train_steps):
            predictor = faults.call(trainer.snapshot, step)
            x = waypoints[step % waypoints.shape[0]]
            q_current, predict_seconds[step] = joint_command(predictor, setup, x, q_current)
            joint_commands[step] = q_current
            try:
                trainer.submit(*setup.sensor(q_current))
            except TrainerError as err:  # the pair is kept: a restart resends it
                faults.recover(err, step)
            num_models[step] = tally.account(trainer.reports, step)
            _pace(start, step + 1 - first, period)
            if checkpoint is not None and (step + 1) // checkpoint.every > checkpointed // checkpoint.every:
                if not trainer.pending()[0].shape[0]:  # every pair so far learned
                    checkpointed = step + 1
                    state = LoopState(
                        checkpointed,
                        q_current.copy(),
                        joint_commands[:checkpointed].copy(),
                        predict_seconds[:checkpointed].copy(),
                        num_models[:checkpointed].copy(),
                        *tally.steps(),
                        setup.sensor.rng.bit_generator.state,
                    )
                    checkpoint.write(state, trainer.model)
        step = num_train_steps
        model = faults.call(trainer.close, max(step - 1, 0))
        if setup.num_train_passes:
            num_models[step - 1] = tally.account(trainer.reports, step - 1)
    predictor = trainer.snapshot()
    if setup.frozen_pass:
        start = time.perf_counter()
        for i, x in enumerate(waypoints):
            q_current, predict_seconds[step] = joint_command(predictor, setup, x, q_current)
            joint_commands[step] = q_current
            num_models[step] = model.num_models
            step += 1
            _pace(start, i + 1, period)

    reached = robot.fk(joint_commands)
    targets = np.tile(waypoints, (setup.num_passes, 1))
    result = TeleopResult(
        targets=targets,
        reached=reached,
        errors=tracking_errors(targets, reached),
        joint_commands=joint_commands,
        pass_index=np.repeat(np.arange(setup.num_passes), waypoints.shape[0]),
        num_models=num_models,
        predict_seconds=predict_seconds,
        update_steps=np.array(tally.update_steps, dtype=int),
        update_seconds=np.array(tally.update_seconds, dtype=float),
        failed_update_steps=np.array(tally.failed_steps, dtype=int),
        new_model_steps=np.array(tally.new_model_steps, dtype=int),
        num_train_passes=setup.num_train_passes,
        frozen_pass=setup.frozen_pass,
        inducing_inputs=_inducing_inputs(model),
        faults=tuple(faults.faults),
    )
    logger.info(
        "teleoperation done: pass RMSE %s m, %d update(s), %d model(s), %d fault(s)",
        np.array2string(result.pass_rmse, precision=4),
        result.update_steps.size,
        model.num_models,
        len(result.faults),
    )
    return result, model


def joint_command(
    predictor, setup: TeleopSetup, x: np.ndarray, q_previous: np.ndarray
) -> tuple[np.ndarray, float]:
    """The joint angles [n] sent for the command x: [d] (predicted, decoded, filtered, clipped).

    :returns: the angles and the duration of the predict call [s].
    """
    start = time.perf_counter()
    mean, _ = predictor.predict(x[np.newaxis, :])
    seconds = time.perf_counter() - start
    q = setup.encoder.decode(mean)[0]
    if setup.lowpass_coefficient is not None:
        q = q_previous + setup.lowpass_coefficient * (q - q_previous)
    return setup.robot.clip(q), seconds


class Sensor:
    """What the loop records of a pose: the training pair, with optional Gaussian sensor noise.

    :param robot: the arm, whose forward kinematics give the position.
    :param encoder: the encoding of joint angles the model learns.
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


def is_real(value) -> bool:
    """Whether ``value`` is a real number (not a bool)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_flag(value, name: str) -> None:
    """Raise a ``ValueError`` naming ``name`` unless ``value`` is True or False."""
    if type(value) not in (bool, np.bool_):
        raise ValueError(f"{name} must be True or False, got {value!r}")


def _restore(state: LoopState, setup: TeleopSetup, num_train_steps: int, *arrays) -> tuple[np.ndarray, int]:
    """Write a checkpoint's steps into the loop's ``arrays`` and its generator state into the sensor's;
    the last joint command and the first step to run."""
    if not 0 < state.step <= num_train_steps:
        raise ValueError(
            f"the checkpoint is at step {state.step}, outside the {num_train_steps} training steps"
        )
    for array, saved in zip(arrays, (state.joint_commands, state.predict_seconds, state.num_models)):
        if np.shape(saved) != (state.step, *array.shape[1:]):
            raise ValueError(
                f"a checkpoint array has shape {np.shape(saved)}, not {(state.step, *array.shape[1:])}"
            )
        array[: state.step] = saved
    setup.sensor.rng.bit_generator.state = state.rng_state
    return _check_start_pose(state.q, setup.robot), state.step


class _Tally:
    """The loop's account of the trainer's reports: the steps of updates, failures and new models."""

    def __init__(self, num_models: int) -> None:
        self.num_models = num_models
        self.update_steps: list[int] = []
        self.update_seconds: list[float] = []
        self.failed_steps: list[int] = []
        self.new_model_steps: list[int] = []
        self._seen = 0

    def account(self, reports: list[UpdateReport], step: int) -> int:
        """Note the reports not seen yet as seen at ``step``; the model count after them."""
        for report in reports[self._seen :]:
            if report.failed:
                self.failed_steps.append(step)
                logger.warning(
                    "update at step %d failed (%s); keeping its %d pair(s) for the next update",
                    step,
                    report.message,
                    report.num_pairs,
                )
            else:
                self.update_steps.append(step)
                self.update_seconds.append(report.seconds)
                logger.debug(
                    "update at step %d: %d pair(s) in %.3f s", step, report.num_pairs, report.seconds
                )
            if report.num_models > self.num_models:
                self.new_model_steps.append(step)
            self.num_models = report.num_models
        self._seen = len(reports)
        return self.num_models

    def steps(self) -> tuple:
        """The update steps and durations, failed-update and new-model steps, and the model count."""
        return (
            tuple(self.update_steps),
            tuple(self.update_seconds),
            tuple(self.failed_steps),
            tuple(self.new_model_steps),
            self.num_models,
        )

    def restore(self, state: LoopState) -> None:
        """Take the account of a checkpoint (whose trainer's reports start afresh)."""
        self.update_steps, self.update_seconds = list(state.update_steps), list(state.update_seconds)
        self.failed_steps, self.new_model_steps = list(state.failed_update_steps), list(state.new_model_steps)
        self.num_models = state.model_count


class _Faults:
    """The loop's faults, each recorded as a :class:`TrainerFault`; restarts follow :class:`Restarts`."""

    def __init__(self, trainer, max_restarts: int) -> None:
        self.trainer = trainer
        self.restarts = Restarts(max_restarts)
        self.faults: list[TrainerFault] = []

    def recover(self, error: TrainerError, step: int) -> None:
        """Record ``error`` at ``step`` and restart the trainer, or raise it when no restart is left."""
        self.restarts.recover(self.trainer, error, self._recorder(step))

    def call(self, method, step: int):
        """``method()``, recovering from trainer faults (and calling it again) while restarts remain."""
        return self.restarts.call(self.trainer, method, self._recorder(step))

    def _recorder(self, step: int):
        def record(error: TrainerError, restarting: bool) -> None:
            self.faults.append(TrainerFault(step, str(error), restarting))
            if restarting:
                logger.warning(
                    "trainer fault at step %d (%s); restarting from the last good model", step, error
                )
            else:
                logger.error("trainer fault at step %d, no restart left: %s", step, error)

        return record


def _pace(start: float, num_done: int, period: float | None) -> None:
    """Sleep until command ``num_done`` of a pass begun at ``start`` is due (no sleep without a period)."""
    if period is not None:
        time.sleep(max(0.0, start + num_done * period - time.perf_counter()))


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


def _check_trained(model, robot: Arm, encoder: AngleEncoder) -> None:
    """Raise a ``ValueError`` unless a trained ``model`` maps this robot's positions to its joints."""
    expected = (robot.workspace_dim, encoder.output_dim)
    actual = (getattr(model, "input_dim", expected[0]), getattr(model, "output_dim", expected[1]))
    if actual != expected:
        raise ValueError(
            f"model was trained with (input_dim, output_dim) {actual}; the robot needs {expected}"
        )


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


def _check_non_negative(value, name: str) -> None:
    if not is_real(value) or not 0 <= value < np.inf:
        raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
