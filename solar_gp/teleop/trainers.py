"""Trainers: what learns the pairs a teleoperation loop records, behind one interface.

Every trainer offers ``submit(X, Y)`` (pairs to learn; never blocks for long), ``snapshot()`` (the
newest predictor; never blocks) and ``close()`` (learn what is left, return the model), a list of
:class:`UpdateReport` in ``reports``, and the pairs not yet learned in ``pending()``. Two implement it:

- :class:`InProcessTrainer` learns in the caller's thread, synchronously, every ``train_every`` pairs
  (the sequential loop of Table I);
- :class:`solar_gp.teleop.runtime.Trainer` learns in a child process beside control (Fig. 5).

Both update through a :class:`Learner`: the model, the pairs it has not learned, and the
:class:`UpdateBudget` that bounds what one update may cost. See docs/runtime.md.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from ..validation import as_count, as_matrix, matching_rows

__all__ = [
    "UPDATE_ERRORS",
    "InProcessTrainer",
    "Learner",
    "Restarts",
    "TrainerError",
    "UpdateBudget",
    "UpdateReport",
    "check_learning_options",
    "predictor_of",
]

logger = logging.getLogger(__name__)

UPDATE_ERRORS = (np.linalg.LinAlgError, ValueError)
"""Exceptions of ``model.update`` a trainer survives: the pairs stay pending for the next update."""


class TrainerError(RuntimeError):
    """The trainer process died (its exit code or traceback is in the message) or did not answer."""


class Restarts:
    """The one rule for a trainer that dies: restart it from its last good model while restarts remain.

    Shared by the teleoperation loop and the ROS trainer node. A trainer that raised
    :class:`TrainerError` is restarted (``trainer.restart()``: a new process from its last good model,
    every pair not yet learned resent) while fewer than ``max_restarts`` restarts were made, over the
    life of this object; the fault after that is raised.

    :param max_restarts: how many restarts are allowed (0: the first fault is raised).
    """

    def __init__(self, max_restarts: int) -> None:
        self.max_restarts = as_count(max_restarts, "max_restarts", minimum=0)
        self.num_restarts = 0

    def recover(self, trainer, error: TrainerError, on_fault) -> None:
        """After ``error``: ``on_fault(error, restarting)``, then restart ``trainer`` or raise ``error``."""
        restarting = self.num_restarts < self.max_restarts
        on_fault(error, restarting)
        if not restarting:
            raise error
        self.num_restarts += 1
        trainer.restart()

    def call(self, trainer, method, on_fault):
        """``method()`` (a method of ``trainer``), recovering and calling again after each fault."""
        while True:
            try:
                return method()
            except TrainerError as err:
                self.recover(trainer, err, on_fault)


@dataclass(frozen=True)
class UpdateReport:
    """What one update did.

    :param num_pairs: pairs learned (or offered, if it failed).
    :param seconds: duration of the update, the artificial slow-down included [s].
    :param num_models: the model's ``num_models`` afterwards.
    :param failed: whether the update raised (its pairs stayed pending).
    :param message: the exception of a failed update.
    :param learned: the submission indices (0-based, in the order pairs were submitted) of the pairs
        learned; empty for a failed update.
    :param iterations: the optimiser iterations the update was allowed (None: the model's own setting).
    :param checkpoint_seconds: in a trainer process, the time spent pickling the model's checkpoint
        after the update [s] (0 elsewhere).
    :param checkpoint_bytes: the size of that checkpoint (0 elsewhere).
    """

    num_pairs: int
    seconds: float
    num_models: int
    failed: bool = False
    message: str = ""
    learned: tuple[int, ...] = ()
    iterations: int | None = None
    checkpoint_seconds: float = 0.0
    checkpoint_bytes: int = 0


@dataclass(frozen=True)
class UpdateBudget:
    """What one update may cost, so that a slow trainer learns less per second but never runs away.

    :param max_pairs: the most pairs one update learns; when more are pending, an even sub-sample in
        submission order (the oldest and the newest included) is learned and the rest stay pending.
        None: every pending pair.
    :param seconds: the target duration of an update [s]: after an update longer than this the
        optimiser iterations of the next ones are cut in proportion (never below ``min_iters``), and
        raised again, up to the model's own ``max_iters``, after one shorter than half of it. None:
        the model's ``max_iters`` always. Needs a model with a ``max_iters`` attribute.
    :param min_iters: the fewest iterations an update is allowed.
    """

    max_pairs: int | None = None
    seconds: float | None = None
    min_iters: int = 1

    def __post_init__(self) -> None:
        if self.max_pairs is not None:
            as_count(self.max_pairs, "max_pairs", minimum=1)
        if self.seconds is not None and not (
            isinstance(self.seconds, (int, float))
            and not isinstance(self.seconds, bool)
            and 0 < self.seconds < np.inf
        ):
            raise ValueError(f"seconds must be a positive finite number or None, got {self.seconds!r}")
        as_count(self.min_iters, "min_iters", minimum=0)

    def choose(self, num_pending: int) -> np.ndarray:
        """Positions (sorted) of the pending pairs the next update learns, of ``num_pending``."""
        if self.max_pairs is None or num_pending <= self.max_pairs:
            return np.arange(num_pending)
        return np.unique(np.round(np.linspace(0, num_pending - 1, self.max_pairs)).astype(int))

    def next_iterations(self, iterations: int, seconds: float, ceiling: int) -> int:
        """The iterations of the next update, after one of ``iterations`` took ``seconds``."""
        if self.seconds is None or self.seconds / 2 <= seconds <= self.seconds:
            return iterations
        proposed = int(iterations * self.seconds / max(seconds, 1e-9))
        if seconds < self.seconds:
            proposed = max(proposed, iterations + 1)
        return int(np.clip(proposed, self.min_iters, ceiling))


def check_learning_options(
    model, budget: UpdateBudget | None, slowdown: float, *, min_batch: int | None = None
) -> None:
    """Raise a ``ValueError`` naming the option unless ``budget`` and ``slowdown`` suit ``model``.

    Logs a warning for a budget whose ``max_pairs`` is below ``min_batch`` (the pairs that start an
    update): every update would then learn fewer pairs than it waited for, and small updates made
    from a lagging predictor's experience are what destabilises learning (docs/runtime.md).
    """
    if not (isinstance(slowdown, (int, float)) and not isinstance(slowdown, bool) and 1 <= slowdown < np.inf):
        raise ValueError(f"slowdown must be a finite number >= 1, got {slowdown!r}")
    if budget is not None and not isinstance(budget, UpdateBudget):
        raise ValueError(f"budget must be an UpdateBudget or None, got {budget!r}")
    if budget is not None and budget.seconds is not None and getattr(model, "max_iters", None) is None:
        raise ValueError(f"a time budget needs a model with max_iters; {type(model).__name__} has none")
    if budget is not None and None not in (budget.max_pairs, min_batch) and budget.max_pairs < min_batch:
        logger.warning(
            "the budget's max_pairs (%d) is below the batch an update waits for (%d): every update "
            "learns fewer pairs than arrived, the rest pile up",
            budget.max_pairs,
            min_batch,
        )


class Learner:
    """A model, the pairs it has not learned yet, and updates within an :class:`UpdateBudget`.

    :param model: an initialised streaming regressor (``update``, ``num_models``).
    :param budget: what one update may cost; None for no bound (every pending pair, the model's
        iterations).
    :param slowdown: a factor >= 1 by which updates are made artificially slower, for lag experiments:
        after each update the learner sleeps ``(slowdown - 1)`` times its duration, and the report
        counts the sleep in the update's duration.
    :param min_batch: the pairs an update waits for, if the caller knows it: a budget capping updates
        below it is warned about (see :func:`check_learning_options`).
    """

    def __init__(
        self,
        model,
        *,
        budget: UpdateBudget | None = None,
        slowdown: float = 1.0,
        min_batch: int | None = None,
    ) -> None:
        check_learning_options(model, budget, slowdown, min_batch=min_batch)
        self.model = model
        self.budget = budget or UpdateBudget()
        self.slowdown = float(slowdown)
        self._ceiling = getattr(model, "max_iters", None)
        self.iterations = self._ceiling
        self._indices: list[np.ndarray] = []
        self._inputs: list[np.ndarray] = []
        self._outputs: list[np.ndarray] = []

    @property
    def num_pending(self) -> int:
        """Pairs added and not learned yet."""
        return sum(i.size for i in self._indices)

    def pending(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs not learned yet: their submission indices [P], X: [P, d] and Y: [P, R]."""
        if not self._indices:
            d, r = getattr(self.model, "input_dim", None) or 0, getattr(self.model, "output_dim", None) or 0
            return np.empty(0, dtype=int), np.empty((0, d)), np.empty((0, r))
        return np.concatenate(self._indices), np.vstack(self._inputs), np.vstack(self._outputs)

    def add(self, indices: np.ndarray, X: np.ndarray, Y: np.ndarray) -> None:
        """Add pairs to learn: their submission indices [N], inputs X: [N, d] and outputs Y: [N, R]."""
        self._indices.append(np.asarray(indices, dtype=int))
        self._inputs.append(X)
        self._outputs.append(Y)

    def update(self, *, everything: bool = False) -> UpdateReport:
        """Learn the pending pairs the budget chooses (all of them with ``everything``).

        A failed update (:data:`UPDATE_ERRORS`) leaves the model as it was and the pairs pending; any
        other exception propagates.
        """
        indices, X, Y = self.pending()
        chosen = np.arange(indices.size) if everything else self.budget.choose(indices.size)
        start = time.perf_counter()
        try:
            self._update(X[chosen], Y[chosen])
        except UPDATE_ERRORS as err:
            seconds = self._slow_down(start)
            message = f"{type(err).__name__}: {err}"
            return UpdateReport(
                chosen.size, seconds, self.model.num_models, True, message, (), self.iterations
            )
        seconds = self._slow_down(start)
        report = UpdateReport(
            chosen.size,
            seconds,
            self.model.num_models,
            learned=tuple(indices[chosen].tolist()),
            iterations=self.iterations,
        )
        kept = np.ones(indices.size, dtype=bool)
        kept[chosen] = False
        self._indices, self._inputs, self._outputs = (
            ([indices[kept]], [X[kept]], [Y[kept]]) if kept.any() else ([], [], [])
        )
        if self.iterations is not None:
            self.iterations = self.budget.next_iterations(self.iterations, seconds, self._ceiling)
        return report

    def _update(self, X: np.ndarray, Y: np.ndarray) -> None:
        """``model.update`` with the iterations this update is allowed (the model's own setting restored)."""
        if self.iterations is None or self.iterations == self._ceiling:
            self.model.update(X, Y)
            return
        self.model.max_iters = self.iterations
        try:
            self.model.update(X, Y)
        finally:
            self.model.max_iters = self._ceiling

    def _slow_down(self, start: float) -> float:
        """Sleep the artificial slow-down of an update begun at ``start``; the update's whole duration."""
        elapsed = time.perf_counter() - start
        if self.slowdown > 1.0:
            time.sleep((self.slowdown - 1.0) * elapsed)
        return time.perf_counter() - start


def predictor_of(model):
    """What control predicts with: the model's snapshot, or the model itself when it has none."""
    return model.snapshot() if callable(getattr(model, "snapshot", None)) else model


class InProcessTrainer:
    """A trainer that learns in the caller's thread: every ``train_every`` pairs submitted, one update.

    :param model: an initialised streaming regressor.
    :param train_every: update after every this many pairs submitted.
    :param use_snapshot: predict through ``model.snapshot()`` (rebuilt after every successful update)
        rather than the live model.
    :param budget: what one update may cost (see :class:`UpdateBudget`); None for no bound.
    """

    def __init__(
        self, model, *, train_every: int = 10, use_snapshot: bool = True, budget: UpdateBudget | None = None
    ) -> None:
        self.train_every = as_count(train_every, "train_every", minimum=1)
        self.use_snapshot = use_snapshot
        self.reports: list[UpdateReport] = []
        """Reports of the updates so far, oldest first."""
        self._learner = Learner(model, budget=budget, min_batch=self.train_every)
        self._predictor = predictor_of(model) if use_snapshot else model
        self._num_submitted = 0
        self._closed = False

    @property
    def model(self):
        """The model being trained."""
        return self._learner.model

    def __enter__(self) -> InProcessTrainer:
        return self

    def __exit__(self, *exc_info) -> None:
        self._closed = True

    def submit(self, X, Y) -> None:
        """Pairs to learn, X: [N, d], Y: [N, R]; an update runs when they complete ``train_every`` pairs."""
        if self._closed:
            raise ValueError("the trainer is closed")
        X, Y = as_matrix(X, "X"), as_matrix(Y, "Y")
        matching_rows(X, Y)
        before = self._num_submitted
        self._num_submitted += X.shape[0]
        self._learner.add(np.arange(before, self._num_submitted), X, Y)
        if self._num_submitted // self.train_every > before // self.train_every:
            self._update(everything=False)

    def snapshot(self):
        """The predictor of the model as of its last successful update."""
        return self._predictor

    def close(self):
        """Learn every pair still pending in one update (kept in ``pending()`` if it fails); the model."""
        if not self._closed and self._learner.num_pending:
            self._update(everything=True)
        self._closed = True
        return self.model

    def pending(self) -> tuple[np.ndarray, np.ndarray]:
        """The pairs ``(X [P, d], Y [P, R])`` submitted and not learned yet, in submission order."""
        _, X, Y = self._learner.pending()
        return X, Y

    def _update(self, *, everything: bool) -> None:
        report = self._learner.update(everything=everything)
        self.reports.append(report)
        if not report.failed and self.use_snapshot:
            self._predictor = predictor_of(self.model)
