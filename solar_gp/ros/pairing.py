"""Pairing the robot's two measurement streams by timestamp: joint states with end-effector positions.

A robot publishes its joint states and its end-effector position on two topics, each message stamped
with the time of the measurement. A training pair is a joint state and a position measured at (nearly)
the same time: :class:`TimestampPairer` matches each new message with the closest unmatched message of
the other stream within a tolerance and forgets messages that found no partner in time.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["TimestampPairer"]


class TimestampPairer:
    """Match joint states with end-effector positions whose stamps differ by at most ``tolerance``.

    :param tolerance: the largest stamp difference of a pair [s].
    :param horizon: messages older than the newest one by more than this wait no longer for a partner
        [s] (at least ``tolerance``).
    """

    def __init__(self, *, tolerance: float, horizon: float = 1.0) -> None:
        if not np.isfinite(tolerance) or tolerance < 0:
            raise ValueError(f"tolerance must be finite and non-negative, got {tolerance!r}")
        if not np.isfinite(horizon) or horizon < tolerance:
            raise ValueError(f"horizon must be finite and at least tolerance ({tolerance}), got {horizon!r}")
        self._tolerance_ns = round(tolerance * 1e9)
        self._horizon_ns = round(horizon * 1e9)
        self._waiting = {"joints": deque(), "position": deque()}
        self.num_unpaired = 0
        """Messages forgotten without a partner so far."""

    def add_joints(self, stamp_ns: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Add a joint state; the pair ``(x, q)`` it completes, or None (it waits for a position)."""
        pair = self._add("joints", "position", stamp_ns, q)
        return None if pair is None else (pair, q)

    def add_position(self, stamp_ns: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Add an end-effector position; the pair ``(x, q)`` it completes, or None."""
        pair = self._add("position", "joints", stamp_ns, x)
        return None if pair is None else (x, pair)

    def _add(self, kind: str, other: str, stamp_ns: int, value: np.ndarray) -> np.ndarray | None:
        """Pair ``value`` with the closest waiting message of ``other``, or keep it waiting."""
        self._forget(stamp_ns)
        candidates = self._waiting[other]
        if candidates:
            gaps = [abs(stamp - stamp_ns) for stamp, _ in candidates]
            best = int(np.argmin(gaps))
            if gaps[best] <= self._tolerance_ns:
                partner = candidates[best][1]
                del candidates[best]
                return partner
        self._waiting[kind].append((stamp_ns, value))
        return None

    def _forget(self, newest_ns: int) -> None:
        for waiting in self._waiting.values():
            while waiting and newest_ns - waiting[0][0] > self._horizon_ns:
                waiting.popleft()
                self.num_unpaired += 1
