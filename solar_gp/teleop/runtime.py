"""The parallel runtime: prediction at a fixed rate while a trainer process learns beside it.

The paper runs SOLAR-GP as ROS nodes: the predictor answers every command at control rate while the
trainer updates the models whenever enough new experience has arrived (0.3-2 Hz on Baxter). Here the
two sides are two processes that share no mutable state (see docs/design.md and docs/runtime.md):

- :class:`Trainer` owns the model in a child process. The control side ``submit``s pairs; the trainer
  learns what has arrived (at least ``min_batch`` pairs, at most what its
  :class:`~solar_gp.teleop.trainers.UpdateBudget` allows) in one update and sends back a predictor,
  which the control side picks up without waiting (``snapshot()``), together with a checkpoint of the
  model. Pairs stay on the control side until a snapshot reports them learned, so a trainer that dies
  loses none: the next ``submit`` or ``snapshot`` raises :class:`~solar_gp.teleop.trainers.TrainerError`
  and ``restart()`` starts a new process from the last checkpoint with every pair not yet learned.
- :func:`run_parallel_teleop` is the teleoperation loop of :mod:`solar_gp.teleop.loop` in wall-clock
  time over a :class:`Trainer` (the paper's Fig. 5).
"""

from __future__ import annotations

import logging
import multiprocessing
import pickle
import queue
import time
import traceback
from dataclasses import replace

import numpy as np

from ..robots.kinematics import Arm
from ..validation import as_count, as_matrix, matching_rows
from .loop import is_real, prepare_run, teleoperate
from .trainers import Learner, TrainerError, UpdateBudget, UpdateReport, check_learning_options, predictor_of

__all__ = ["Trainer", "run_parallel_teleop"]

logger = logging.getLogger(__name__)

DEFAULT_MIN_BATCH = 50
"""The fewest pairs an update learns, by default: updates of 10 pairs learned from a lagging predictor
diverged in 18 of 32 runs of the lag table, updates of 50 in none of 48 (docs/runtime.md)."""


class Trainer:
    """A child process that trains one initialised streaming regressor on pairs sent to it.

    Use it as a context manager; leaving the block normally closes it (``close``), leaving on an
    exception stops the process at once (``terminate``)::

        with Trainer(model) as trainer:
            trainer.submit(X, Y)            # never blocks
            predictor = trainer.snapshot()  # the newest snapshot received; never blocks
        model = trainer.model               # the trained model, back from the process

    Faults: every ``submit`` and ``snapshot`` checks that the process lives; once it has died (killed,
    or an exception other than a failed update), they raise :class:`TrainerError` with its exit code
    or traceback, and keep raising until :meth:`restart`. Every pair submitted stays on the control
    side (:meth:`pending`) until a snapshot reports it learned; each snapshot comes with a checkpoint of
    the model (its pickle, kept as bytes: the model as of that snapshot), from which :meth:`restart`
    starts a new process and resends the pending pairs. The cost: one pickle of the model per update in
    the child, and its bytes sent and held here (see docs/runtime.md).

    :param model: an initialised streaming regressor (``update``, ``predict``, ``is_initialized``,
        ``num_models``, ``input_dim``, ``output_dim``: a :class:`~solar_gp.local.solar.SolarGP` or a
        baseline); it is copied into the process, so train it only there.
    :param min_batch: the fewest pairs an update learns (:data:`DEFAULT_MIN_BATCH`).
    :param budget: what one update may cost (pairs, duration): see
        :class:`~solar_gp.teleop.trainers.UpdateBudget`. None: every pair that has arrived, the
        model's iterations.
    :param slowdown: a factor >= 1 by which the trainer is slowed artificially (it sleeps
        ``slowdown - 1`` times each update's duration after it), to study lag.
    :param start_method: ``multiprocessing`` start method; None for the platform's default (fork on
        Linux up to Python 3.13). With ``"spawn"`` or ``"forkserver"`` the child imports the main
        module again: start the trainer from under ``if __name__ == "__main__":``.
    """

    def __init__(
        self,
        model,
        *,
        min_batch: int = DEFAULT_MIN_BATCH,
        budget: UpdateBudget | None = None,
        slowdown: float = 1.0,
        start_method: str | None = None,
    ) -> None:
        for name in ("update", "predict", "is_initialized"):
            if not hasattr(model, name):
                raise TypeError(f"model must be a streaming regressor; {type(model).__name__} lacks {name!r}")
        if not model.is_initialized:
            raise ValueError("the model must be initialised before its trainer starts")
        self.min_batch = as_count(min_batch, "min_batch", minimum=1)
        check_learning_options(model, budget, slowdown, min_batch=self.min_batch)
        self.budget, self.slowdown = budget, float(slowdown)
        self._input_dim, self._output_dim = model.input_dim, model.output_dim
        self._context = multiprocessing.get_context(start_method)
        self._snapshot = predictor_of(model)
        self._checkpoint = pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL)
        self._first_model = model  # the first process starts from the model itself (no unpickling)
        self._pending: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._num_submitted = 0
        self.model = None
        """After ``close``: the trained model (the last checkpoint, unpickled)."""
        self.reports: list[UpdateReport] = []
        """Reports of the updates received so far, over every process, oldest first."""
        self.num_restarts = 0
        """How many times :meth:`restart` started a new process."""
        self._closed = False
        self._failure: str | None = None
        self._start()

    @property
    def pid(self) -> int | None:
        """The process id of the current trainer process."""
        return self._process.pid

    @property
    def unlearned(self) -> tuple[np.ndarray, np.ndarray]:
        """The pairs ``(X, Y)`` not reported learned (after ``close``: those its last update failed on)."""
        return self.pending()

    def __enter__(self) -> Trainer:
        return self

    def __exit__(self, *exc_info) -> None:
        if exc_info[0] is None:
            self.close()
        else:
            self.terminate()

    def submit(self, X, Y) -> None:
        """Send pairs to be learned. X: [N, d], Y: [N, R] (checked here, before they are sent).

        The pairs are kept here until a snapshot reports them learned, even when this raises.

        :raises TrainerError: if the trainer process has died.
        """
        if self._closed:
            raise ValueError("the trainer is closed")
        X = as_matrix(X, "X", columns=self._input_dim)
        Y = as_matrix(Y, "Y", columns=self._output_dim)
        matching_rows(X, Y)
        first = self._num_submitted
        for i in range(X.shape[0]):
            self._pending[first + i] = (X[i].copy(), Y[i].copy())
        self._num_submitted += X.shape[0]
        self._check_alive(receive=False)
        self._inbox.put(("pairs", np.arange(first, self._num_submitted), X, Y))

    def snapshot(self):
        """The newest predictor the trainer has sent (the initial model's until its first update).

        :raises TrainerError: if the trainer process has died; :attr:`last_snapshot` still serves.
        """
        if not self._closed:
            self._check_alive(receive=True)
        return self._snapshot

    @property
    def last_snapshot(self):
        """The newest predictor received, whatever the state of the process (never raises)."""
        return self._snapshot

    def pending(self) -> tuple[np.ndarray, np.ndarray]:
        """The pairs ``(X [P, d], Y [P, R])`` submitted and not reported learned, in submission order."""
        if not self._pending:
            return np.empty((0, self._input_dim)), np.empty((0, self._output_dim))
        rows = [self._pending[i] for i in sorted(self._pending)]
        return np.vstack([x for x, _ in rows]), np.vstack([y for _, y in rows])

    def close(self, timeout: float = 600.0):
        """Learn the pairs still pending (whatever their number), stop the process, return the model.

        If that last update fails, its pairs stay in :meth:`pending` (and its report says so).

        :param timeout: seconds to wait for the last update [s].
        :raises TrainerError: if the process died or did not finish within ``timeout`` (the trainer can
            then be restarted and closed again).
        """
        if self._closed:
            return self.model
        self._check_alive(receive=True)
        self._inbox.put(("stop",))
        deadline = time.monotonic() + timeout
        while not self._finished:
            if time.monotonic() > deadline:
                self._fail(f"the trainer did not finish within {timeout:g} s")
            if self._outbox.poll(0.05):
                self._receive()
            elif not self._process.is_alive():
                self._receive()
                if not self._finished:
                    self._fail(f"the trainer process died (exit code {self._process.exitcode})")
        self._process.join(timeout=10.0)
        self._shut()
        self.model = pickle.loads(self._checkpoint)
        self._closed = True
        return self.model

    def restart(self) -> None:
        """Start a new trainer process from the last checkpoint, resending every pair not yet learned."""
        if self._closed:
            raise ValueError("the trainer is closed")
        self._stop()
        self.num_restarts += 1
        logger.warning(
            "restarting the trainer (restart %d) with %d pair(s) not yet learned",
            self.num_restarts,
            len(self._pending),
        )
        self._failure = None
        self._start()

    def terminate(self) -> None:
        """Stop the process at once and close the trainer (what it learned since its last snapshot is
        lost; the pairs are not: see :meth:`pending`)."""
        self._stop()
        self._closed = True

    def _start(self) -> None:
        """Start a process from the checkpoint (the model itself at first), with the pending pairs."""
        source = self._checkpoint if self._first_model is None else self._first_model
        self._first_model = None
        indices = np.array(sorted(self._pending), dtype=int)
        X, Y = self.pending()
        self._inbox = self._context.Queue()
        self._inbox.cancel_join_thread()  # exit never waits to feed a dead process
        self._outbox, writer = self._context.Pipe(duplex=False)
        self._process = self._context.Process(
            target=_train,
            args=(
                source,
                (indices, X, Y),
                self._inbox,
                writer,
                self.min_batch,
                self.budget,
                self.slowdown,
            ),
            daemon=True,
        )
        self._process.start()
        writer.close()  # the child holds the only writer: its death reads as end of file here
        self._finished = False

    def _stop(self) -> None:
        """Kill the current process if it lives, and release its queue and pipe."""
        if self._process.is_alive():
            self._process.kill()
        self._process.join(timeout=10.0)
        self._shut()

    def _shut(self) -> None:
        """Release the queue and the pipe of the current process."""
        self._inbox.close()
        self._outbox.close()

    def _check_alive(self, *, receive: bool) -> None:
        """Raise :class:`TrainerError` if the process has died; take its messages when ``receive``."""
        if self._failure is not None:
            raise TrainerError(self._failure)
        if receive:
            self._receive()
        if not self._process.is_alive():
            self._receive()
            self._fail(f"the trainer process died (exit code {self._process.exitcode})")

    def _receive(self) -> None:
        """Take every message waiting, without blocking (but for the rest of one being sent)."""
        try:
            while not self._finished and self._outbox.poll():
                kind, payload = self._outbox.recv()
                if kind == "update":
                    self._accept(*payload)
                elif kind == "finished":
                    self._finished = True
                else:
                    self._fail(f"the trainer process failed:\n{payload}")
        except (EOFError, OSError):
            self._process.join(timeout=1.0)
            self._fail(f"the trainer process died (exit code {self._process.exitcode})")

    def _accept(self, report: UpdateReport, snapshot, checkpoint: bytes | None) -> None:
        self.reports.append(report)
        if report.failed:
            return
        self._snapshot, self._checkpoint = snapshot, checkpoint
        for index in report.learned:
            del self._pending[index]

    def _fail(self, message: str):
        """Note the process as failed (stopping it) and raise :class:`TrainerError` with ``message``."""
        self._failure = message
        self._stop()
        logger.error("%s; %d pair(s) not yet learned are kept", message.splitlines()[0], len(self._pending))
        raise TrainerError(message)


def _train(source, pending, inbox, outbox, min_batch: int, budget, slowdown: float) -> None:
    """The trainer process: learn batches of at least ``min_batch`` pairs until told to stop.

    ``source`` is the model, or a checkpoint of it (its pickle); ``pending`` the pairs to learn first,
    ``(indices [P], X [P, d], Y [P, R])``.

    Messages out: ``("update", (report, snapshot, checkpoint))`` after each update (``None, None`` for
    a failed one), ``("finished", None)`` after the stop, ``("error", traceback)`` on a crash.
    """
    parent = multiprocessing.parent_process()  # the control process, whatever the start method
    try:
        model = pickle.loads(source) if isinstance(source, bytes) else source
        learner = Learner(model, budget=budget, slowdown=slowdown)
        if pending[0].size:
            learner.add(*pending)
        stopping = waiting = False
        while not stopping:
            messages = [_next_message(inbox, parent)] if waiting or learner.num_pending < min_batch else []
            while True:
                try:
                    messages.append(inbox.get_nowait())
                except queue.Empty:
                    break
            for message in messages:
                if message[0] == "stop":
                    stopping = True
                else:
                    learner.add(*message[1:])
            if learner.num_pending and (stopping or learner.num_pending >= min_batch):
                report = learner.update(everything=stopping)
                waiting = report.failed  # retry a failed update only when new pairs arrive
                outbox.send(("update", _outcome(learner.model, report)))
        outbox.send(("finished", None))
    except Exception:
        outbox.send(("error", traceback.format_exc()))
    finally:
        outbox.close()


def _next_message(inbox, parent):
    """The next message from the control side; exit if the control process has gone.

    ``parent`` is :func:`multiprocessing.parent_process` of the trainer: the process that started it
    under every start method (under ``forkserver`` the operating system's parent is the fork server,
    and under ``spawn`` the control process may die while the child is still importing).
    """
    while True:
        try:
            return inbox.get(timeout=1.0)
        except queue.Empty:
            if not parent.is_alive():
                raise SystemExit(0) from None


def _outcome(model, report: UpdateReport) -> tuple:
    """``(report, snapshot, checkpoint)`` of an update; no snapshot nor checkpoint for a failed one."""
    if report.failed:
        return report, None, None
    start = time.perf_counter()
    checkpoint = pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL)
    timed = replace(report, checkpoint_seconds=time.perf_counter() - start, checkpoint_bytes=len(checkpoint))
    return timed, predictor_of(model), checkpoint


def run_parallel_teleop(
    model,
    robot: Arm,
    waypoints,
    *,
    q0,
    rate_hz: float = 50.0,
    num_init: int = 25,
    init_jitter_degrees: float = 3.0,
    min_batch: int = DEFAULT_MIN_BATCH,
    budget: UpdateBudget | None = None,
    num_train_passes: int = 3,
    frozen_pass: bool = True,
    lowpass_coefficient: float | None = None,
    position_noise: float = 0.0,
    joint_noise_degrees: float = 0.0,
    max_restarts: int = 0,
    slowdown: float = 1.0,
    rng: np.random.Generator | int | None = None,
    start_method: str | None = None,
):
    """Teleoperate ``robot`` along ``waypoints`` at ``rate_hz`` while a :class:`Trainer` learns.

    Each step commands the next waypoint, predicts with the newest snapshot, moves (filtered, clipped),
    sends the recorded pair to the trainer and sleeps until the next tick (the loop of
    :func:`solar_gp.teleop.loop.teleoperate`). Results vary from run to run with the machine's
    timing: how many pairs each update gets depends on how long updates take.

    The options shared with :func:`~solar_gp.teleop.loop.run_teleop` mean the same there (an
    initialised model continues learning, without initial pairs); the others:

    :param rate_hz: command rate [Hz].
    :param min_batch: the fewest pairs one update learns (:data:`DEFAULT_MIN_BATCH`: 1 s of commands at
        50 Hz).
    :param budget: what one update may cost; see :class:`~solar_gp.teleop.trainers.UpdateBudget`.
    :param max_restarts: how many times a trainer that dies is restarted from its last good model
        (each fault is recorded in the result); one more fault raises its ``TrainerError``.
    :param slowdown: slow the trainer artificially by this factor (see :class:`Trainer`).
    :param start_method: see :class:`Trainer`.
    :returns: ``(result, model)``: a :class:`~solar_gp.teleop.loop.TeleopResult` whose update steps are
        the steps at which each update's snapshot was first used (the last training pass's final update
        at its last step), and the trained model.
    """
    if not is_real(rate_hz) or not 0 < rate_hz < np.inf:
        raise ValueError(f"rate_hz must be a positive finite number, got {rate_hz!r}")
    as_count(min_batch, "min_batch", minimum=1)
    as_count(max_restarts, "max_restarts", minimum=0)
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
    trainer = Trainer(model, min_batch=min_batch, budget=budget, slowdown=slowdown, start_method=start_method)
    return teleoperate(trainer, setup, period=1.0 / rate_hz, max_restarts=max_restarts)
