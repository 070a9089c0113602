"""The parallel runtime: prediction at a fixed rate while a trainer process learns beside it.

The paper runs SOLAR-GP as ROS nodes: the predictor answers every command at control rate while the
trainer updates the models whenever enough new experience has arrived (0.3-2 Hz on Baxter). Here the
two sides are two processes that share no mutable state (DESIGN.md):

- :class:`Trainer` owns the model in a child process. The control side ``submit``s pairs; the trainer
  learns whatever has arrived (at least ``min_batch`` pairs) in one update and sends back a predictor,
  which the control side picks up without waiting (``snapshot()``): the model's
  :class:`~solar_gp.local.snapshot.PredictorSnapshot`, or for a model without one (the baselines) a
  copy of the model itself. An update that fails keeps its pairs for the next one, as in the
  sequential loop.
- :func:`run_parallel_teleop` is the teleoperation protocol of the paper's Fig. 5 in wall-clock time:
  one command every ``1 / rate_hz`` seconds, predicted with the newest snapshot, the reached pose sent
  to the trainer as a new pair; after the training passes the trainer learns what is left and hands the
  model back, and the frozen pass runs on its final snapshot.
"""

from __future__ import annotations

import logging
import multiprocessing
import queue
import time
import traceback
from dataclasses import dataclass

import numpy as np

from ..robots.kinematics import Arm
from ..validation import as_count, as_matrix, matching_rows
from .loop import (
    UPDATE_ERRORS,
    _check_run,
    _initialize,
    _is_real,
    _joint_command,
    _result,
    _Sensor,
)

__all__ = ["Trainer", "TrainerError", "UpdateReport", "run_parallel_teleop"]

logger = logging.getLogger(__name__)

_STOP = "stop"


class TrainerError(RuntimeError):
    """The trainer process failed (its traceback is in the message) or did not answer in time."""


@dataclass(frozen=True)
class UpdateReport:
    """What one update in the trainer process did.

    :param num_pairs: pairs learned (or kept, if it failed).
    :param seconds: duration of ``model.update``.
    :param num_models: the model's ``num_models`` afterwards.
    :param failed: whether the update raised (its pairs were kept for the next one).
    :param message: the exception of a failed update.
    """

    num_pairs: int
    seconds: float
    num_models: int
    failed: bool = False
    message: str = ""


class Trainer:
    """A child process that trains one initialised streaming regressor on pairs sent to it.

    Use it as a context manager; leaving the block stops the process (``close``)::

        with Trainer(model, min_batch=10) as trainer:
            trainer.submit(X, Y)            # never blocks
            predictor = trainer.snapshot()  # the newest snapshot received; never blocks
        model = trainer.model               # the trained model, back from the process

    :param model: an initialised streaming regressor (``update``, ``predict``, ``is_initialized``,
        ``num_models``, ``input_dim``, ``output_dim``: a :class:`~solar_gp.local.solar.SolarGP` or a
        baseline); it is copied into the process, so train it only there.
    :param min_batch: the fewest pairs an update learns (all that have arrived, if more).
    :param start_method: ``multiprocessing`` start method; None for the platform's default (fork on
        Linux up to Python 3.13). With ``"spawn"`` or ``"forkserver"`` the child imports the main
        module again: start the trainer from under ``if __name__ == "__main__":``.
    """

    def __init__(self, model, *, min_batch: int = 10, start_method: str | None = None) -> None:
        for name in ("update", "predict", "is_initialized"):
            if not hasattr(model, name):
                raise TypeError(f"model must be a streaming regressor; {type(model).__name__} lacks {name!r}")
        if not model.is_initialized:
            raise ValueError("the model must be initialised before its trainer starts")
        self.min_batch = as_count(min_batch, "min_batch", minimum=1)
        self._input_dim, self._output_dim = model.input_dim, model.output_dim
        self._snapshot = _predictor(model)
        self.model = None
        self.reports: list[UpdateReport] = []
        """Reports of the updates received so far, oldest first."""
        self.unlearned = (np.empty((0, self._input_dim)), np.empty((0, self._output_dim)))
        """After ``close``: the pairs ``(X, Y)`` the last update failed to learn (none normally)."""
        context = multiprocessing.get_context(start_method)
        self._inbox = context.Queue()
        self._outbox = context.Queue()
        self._process = context.Process(
            target=_train, args=(model, self._inbox, self._outbox, self.min_batch), daemon=True
        )
        self._process.start()
        self._closed = False

    def __enter__(self) -> Trainer:
        return self

    def __exit__(self, *exc_info) -> None:
        if exc_info[0] is None:
            self.close()
        else:
            self.terminate()

    def submit(self, X, Y) -> None:
        """Send pairs to be learned. X: [N, d], Y: [N, R] (checked here, before they are sent)."""
        if self._closed:
            raise ValueError("the trainer is closed")
        X = as_matrix(X, "X", columns=self._input_dim)
        Y = as_matrix(Y, "Y", columns=self._output_dim)
        matching_rows(X, Y)
        self._inbox.put((X, Y))

    def snapshot(self):
        """The newest predictor the trainer has sent (the initial model's until its first update)."""
        self._receive(block=False)
        return self._snapshot

    def close(self, timeout: float = 600.0):
        """Learn the pairs still waiting (whatever their number), stop the process, return the model.

        If that last update fails, its pairs are kept in ``unlearned`` (and its report says so).

        :param timeout: seconds to wait for the last update and the model [s].
        :raises TrainerError: if the process failed or did not answer within ``timeout``.
        """
        if self._closed:
            return self.model
        self._inbox.put(_STOP)
        deadline = time.monotonic() + timeout
        while self.model is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.terminate()
                raise TrainerError(f"the trainer did not hand the model back within {timeout:g} s")
            self._receive(block=True, timeout=min(remaining, 1.0))
            if self.model is None and not self._process.is_alive():
                self._receive(block=False)
                if self.model is None:
                    self.terminate()
                    raise TrainerError(f"the trainer process died (exit code {self._process.exitcode})")
        self._process.join(timeout=10.0)
        self._closed = True
        return self.model

    def terminate(self) -> None:
        """Stop the process at once (its model is lost)."""
        if self._process.is_alive():
            self._process.terminate()
        self._process.join(timeout=10.0)
        self._closed = True

    def _receive(self, *, block: bool, timeout: float | None = None) -> None:
        """Take every message waiting (the first one within ``timeout`` when ``block``)."""
        while True:
            try:
                kind, payload = self._outbox.get(block=block, timeout=timeout)
            except queue.Empty:
                return
            block = False
            if kind == "update":
                report, snapshot = payload
                self.reports.append(report)
                if snapshot is not None:
                    self._snapshot = snapshot
            elif kind == "model":
                self.model, self.unlearned = payload
            else:
                self.terminate()
                raise TrainerError(f"the trainer process failed:\n{payload}")


def _predictor(model):
    """What the control side predicts with: the model's snapshot, or the model (copied when sent)."""
    return model.snapshot() if callable(getattr(model, "snapshot", None)) else model


def _train(model, inbox, outbox, min_batch: int) -> None:
    """The trainer process: learn batches of at least ``min_batch`` pairs until told to stop."""
    try:
        inputs: list[np.ndarray] = []
        outputs: list[np.ndarray] = []
        stopping = False
        while True:
            items = [inbox.get()]
            while True:
                try:
                    items.append(inbox.get_nowait())
                except queue.Empty:
                    break
            for item in items:
                if isinstance(item, str) and item == _STOP:
                    stopping = True
                else:
                    inputs.append(item[0])
                    outputs.append(item[1])
            num_pairs = sum(x.shape[0] for x in inputs)
            if num_pairs and (num_pairs >= min_batch or stopping):
                start = time.perf_counter()
                try:
                    model.update(np.vstack(inputs), np.vstack(outputs))
                except UPDATE_ERRORS as err:
                    report = UpdateReport(
                        num_pairs, time.perf_counter() - start, model.num_models, True, repr(err)
                    )
                    outbox.put(("update", (report, None)))
                    if stopping:
                        break
                    continue
                report = UpdateReport(num_pairs, time.perf_counter() - start, model.num_models)
                outbox.put(("update", (report, _predictor(model))))
                inputs.clear()
                outputs.clear()
            if stopping:
                break
        unlearned = (
            (np.vstack(inputs), np.vstack(outputs))
            if inputs
            else (np.empty((0, model.input_dim)), np.empty((0, model.output_dim)))
        )
        outbox.put(("model", (model, unlearned)))
    except Exception:
        outbox.put(("error", traceback.format_exc()))


def run_parallel_teleop(
    model,
    robot: Arm,
    waypoints,
    *,
    q0,
    rate_hz: float = 50.0,
    num_init: int = 25,
    init_jitter_degrees: float = 3.0,
    min_batch: int = 10,
    num_train_passes: int = 3,
    frozen_pass: bool = True,
    lowpass_coefficient: float | None = None,
    position_noise: float = 0.0,
    joint_noise_degrees: float = 0.0,
    rng: np.random.Generator | int | None = None,
    start_method: str | None = None,
):
    """Teleoperate ``robot`` along ``waypoints`` at ``rate_hz`` while a :class:`Trainer` learns.

    Each step commands the next waypoint, predicts with the newest snapshot, moves (filtered, clipped),
    sends the reached pair to the trainer and sleeps until the next tick. Results vary from run to run
    with the machine's timing: how many pairs each update gets depends on how long updates take.

    :param model: an uninitialised streaming regressor (SolarGP or a baseline); see :class:`Trainer`.
    :param rate_hz: command rate [Hz].
    :param min_batch: the fewest pairs one update learns.
    :param position_noise: sensor noise on the recorded positions [m]; see
        :func:`~solar_gp.teleop.loop.run_teleop`.
    :param joint_noise_degrees: sensor noise on the recorded joint angles [deg]; see
        :func:`~solar_gp.teleop.loop.run_teleop`.
    :param start_method: see :class:`Trainer`.
    :returns: ``(result, model)``: a :class:`~solar_gp.teleop.loop.TeleopResult` whose update steps are
        the steps at which each update's snapshot was first used (the last training pass's final update
        at its last step), and the trained model.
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
    if not _is_real(rate_hz) or not 0 < rate_hz < np.inf:
        raise ValueError(f"rate_hz must be a positive finite number, got {rate_hz!r}")
    as_count(min_batch, "min_batch", minimum=1)

    rng = np.random.default_rng(rng)
    encoder = _initialize(model, robot, q0, num_init, init_jitter_degrees, rng)
    sense = _Sensor(robot, encoder, position_noise, joint_noise_degrees, rng)
    num_passes = num_train_passes + int(frozen_pass)
    num_steps = num_passes * waypoints.shape[0]
    joint_commands = np.empty((num_steps, robot.num_joints))
    predict_seconds = np.empty(num_steps)
    num_models = np.empty(num_steps, dtype=int)
    update_steps: list[int] = []
    new_model_steps: list[int] = []
    failed_steps: list[int] = []
    period = 1.0 / rate_hz
    q_current = q0
    step = 0

    def account(reports, first: int, at_step: int, before: int) -> int:
        """Note the reports from index ``first`` as arrived at ``at_step``; the model count after them."""
        for report in reports[first:]:
            (failed_steps if report.failed else update_steps).append(at_step)
            if report.num_models > before:
                new_model_steps.append(at_step)
            before = report.num_models
        return before

    with Trainer(model, min_batch=min_batch, start_method=start_method) as trainer:
        models_now = model.num_models
        seen = 0
        start = time.perf_counter()
        for _ in range(num_train_passes):
            for x in waypoints:
                predictor = trainer.snapshot()
                models_now = account(trainer.reports, seen, step, models_now)
                seen = len(trainer.reports)
                q_current, predict_seconds[step] = _joint_command(
                    predictor, encoder, robot, x, q_current, lowpass_coefficient
                )
                joint_commands[step] = q_current
                trainer.submit(*sense(q_current))
                num_models[step] = models_now
                step += 1
                time.sleep(max(0.0, start + step * period - time.perf_counter()))
        trained = trainer.close()
        if num_train_passes:
            models_now = account(trainer.reports, seen, step - 1, models_now)
            num_models[step - 1] = models_now
        update_seconds = [r.seconds for r in trainer.reports if not r.failed]
    predictor = _predictor(trained)
    if frozen_pass:
        start = time.perf_counter()
        for i, x in enumerate(waypoints):
            q_current, predict_seconds[step] = _joint_command(
                predictor, encoder, robot, x, q_current, lowpass_coefficient
            )
            joint_commands[step] = q_current
            num_models[step] = trained.num_models
            step += 1
            time.sleep(max(0.0, start + (i + 1) * period - time.perf_counter()))

    result = _result(
        trained,
        robot,
        waypoints,
        joint_commands,
        num_models,
        predict_seconds,
        (update_steps, update_seconds, failed_steps, new_model_steps),
        num_train_passes,
        frozen_pass,
    )
    logger.info(
        "parallel teleoperation done: pass RMSE %s m, %d update(s), %d model(s)",
        np.array2string(result.pass_rmse, precision=4),
        len(update_steps),
        trained.num_models,
    )
    return result, trained
