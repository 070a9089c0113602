"""How a node process is scheduled: the executor that runs its callbacks, its priority, its niceness.

A robot runs its control nodes at a real-time priority (``SCHED_FIFO``: a runnable thread of such a
process preempts every thread at normal priority) and its background work niced (a higher nice value:
it gets the CPU when nothing else wants it), so that training can never starve the command path. A
:class:`Scheduling` names what one node process gets; :func:`apply_scheduling` sets it on the calling
process before ROS starts, so the middleware's threads, started afterwards, inherit it (on Linux a
thread's policy and nice value pass to the threads and processes it starts). See docs/ros.md.
"""

from __future__ import annotations

import contextlib
import logging
import os
from dataclasses import dataclass

from rclpy.executors import Executor, MultiThreadedExecutor, SingleThreadedExecutor

from ..validation import check_choice

__all__ = ["EXECUTORS", "Scheduling", "apply_scheduling", "current_scheduling", "make_executor", "scheduled"]

logger = logging.getLogger(__name__)

EXECUTORS = ("multi-threaded", "single-threaded")
"""The executors a node can run on: rclpy's ``MultiThreadedExecutor`` (two threads, callbacks handed
to a thread pool) and ``SingleThreadedExecutor`` (callbacks run in the spinning thread, less overhead
per message). rclpy's experimental ``EventsExecutor`` is not offered: in rclpy 9.1 it did not stop on
SIGINT and kept a core busy while idle."""

_NICE_RANGE = (-20, 19)


@dataclass(frozen=True)
class Scheduling:
    """The executor and priority of one node process.

    :param executor: one of :data:`EXECUTORS`.
    :param fifo_priority: None for the normal policy (``SCHED_OTHER``), or a real-time priority 1..99
        (``SCHED_FIFO``; higher runs first; needs ``CAP_SYS_NICE`` or an ``rtprio`` limit).
    :param nice: the nice value under the normal policy, -20..19 (lower runs first; below the current
        value needs ``CAP_SYS_NICE`` or a ``nice`` limit). Ignored by ``SCHED_FIFO``.
    """

    executor: str = "multi-threaded"
    fifo_priority: int | None = None
    nice: int = 0

    def __post_init__(self) -> None:
        check_choice(self.executor, "executor", EXECUTORS)
        low, high = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
        if self.fifo_priority is not None and not (
            isinstance(self.fifo_priority, int) and low <= self.fifo_priority <= high
        ):
            raise ValueError(
                f"fifo_priority must be None or an integer in {low}..{high}, got {self.fifo_priority!r}"
            )
        if not (isinstance(self.nice, int) and _NICE_RANGE[0] <= self.nice <= _NICE_RANGE[1]):
            raise ValueError(
                f"nice must be an integer in {_NICE_RANGE[0]}..{_NICE_RANGE[1]}, got {self.nice!r}"
            )

    def arguments(self) -> list[str]:
        """The options of ``solar-gp ros predictor|trainer|sim-arm`` that ask for this scheduling."""
        arguments = ["--executor", self.executor, "--nice", str(self.nice)]
        if self.fifo_priority is not None:
            arguments += ["--fifo-priority", str(self.fifo_priority)]
        return arguments


def apply_scheduling(scheduling: Scheduling) -> str:
    """Set the calling thread's policy and nice value (call it before ``rclpy.init``); what is in effect.

    The policy is set explicitly either way (``SCHED_OTHER`` without ``fifo_priority``), so a node
    started by a real-time process does not inherit its priority. A priority this process may not
    take is logged as a warning saying how to permit it, and the process runs on as it was.

    :returns: :func:`current_scheduling` afterwards.
    """
    if scheduling.fifo_priority is None:
        policy, priority, wanted = os.SCHED_OTHER, 0, "the normal policy (SCHED_OTHER)"
    else:
        policy, priority = os.SCHED_FIFO, scheduling.fifo_priority
        wanted = f"SCHED_FIFO priority {priority}"
    if (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) != (policy, priority):
        try:
            os.sched_setscheduler(0, policy, os.sched_param(priority))
        except PermissionError as err:
            logger.warning(
                "cannot run at %s (%s): a real-time priority needs CAP_SYS_NICE (e.g. root, or "
                "`setcap cap_sys_nice+ep` on the interpreter) or an rtprio limit (/etc/security/limits.conf, "
                "`ulimit -r`); running at %s",
                wanted,
                err,
                current_scheduling(),
            )
    current = os.getpriority(os.PRIO_PROCESS, 0)
    if scheduling.nice != current:
        try:
            os.setpriority(os.PRIO_PROCESS, 0, scheduling.nice)
        except PermissionError as err:
            logger.warning(
                "cannot set nice %d (%s): a nice value below the current %d needs CAP_SYS_NICE or a nice "
                "limit (/etc/security/limits.conf); running at %s",
                scheduling.nice,
                err,
                current,
                current_scheduling(),
            )
    return current_scheduling()


@contextlib.contextmanager
def scheduled(scheduling: Scheduling | None):
    """:func:`apply_scheduling` for a ``with`` block (nothing for None), then the calling thread's
    policy and nice value as they were; yields :func:`current_scheduling` inside the block."""
    if scheduling is None:
        yield current_scheduling()
        return
    policy, priority = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    nice = os.getpriority(os.PRIO_PROCESS, 0)
    try:
        yield apply_scheduling(scheduling)
    finally:
        with contextlib.suppress(PermissionError):
            os.sched_setscheduler(0, policy, os.sched_param(priority))
            os.setpriority(os.PRIO_PROCESS, 0, nice)


def current_scheduling() -> str:
    """The calling thread's policy and priority, as text: ``SCHED_FIFO 50`` or ``SCHED_OTHER nice 10``."""
    if os.sched_getscheduler(0) == os.SCHED_FIFO:
        return f"SCHED_FIFO {os.sched_getparam(0).sched_priority}"
    return f"SCHED_OTHER nice {os.getpriority(os.PRIO_PROCESS, 0)}"


def make_executor(name: str, **kwargs) -> Executor:
    """The executor :data:`EXECUTORS` names; ``kwargs`` (``context``) go to its constructor."""
    if name == "multi-threaded":
        return MultiThreadedExecutor(num_threads=2, **kwargs)
    if name == "single-threaded":
        return SingleThreadedExecutor(**kwargs)
    raise ValueError(f"executor must be one of {EXECUTORS}, got {name!r}")
