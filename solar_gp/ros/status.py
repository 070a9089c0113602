"""Node status on ``diagnostic_msgs/DiagnosticStatus`` topics, and the record of dropped messages.

Each node publishes its state at a fixed rate as a ``DiagnosticStatus``: ``level`` OK, WARN or ERROR, a
one-line ``message`` and named ``values`` (counts, ages, flags). :func:`status_values` reads them back.
"""

from __future__ import annotations

from collections import Counter

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

__all__ = ["DropLog", "status_message", "status_values"]

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def status_message(name: str, level: bytes, message: str, values: dict) -> DiagnosticStatus:
    """A ``DiagnosticStatus`` with ``values`` as text (booleans as ``true``/``false``)."""

    def text(value) -> str:
        return str(value).lower() if isinstance(value, bool) else str(value)

    return DiagnosticStatus(
        level=level,
        name=name,
        message=message,
        values=[KeyValue(key=key, value=text(value)) for key, value in values.items()],
    )


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    """The values of a status message, by key."""
    return {pair.key: pair.value for pair in status.values}


class DropLog:
    """Counts the messages a node dropped, by kind, and logs each reason (at most once a second).

    :param logger: the node's logger (``node.get_logger()``).
    """

    def __init__(self, logger) -> None:
        self._logger = logger
        self.counts: Counter[str] = Counter()
        self.last_reason = ""

    def drop(self, kind: str, reason: str) -> None:
        """Record that a message of ``kind`` was dropped because of ``reason``."""
        self.counts[kind] += 1
        self.last_reason = f"{kind}: {reason}"
        self._logger.warning(f"dropped a {kind} message: {reason}", throttle_duration_sec=1.0)

    def values(self) -> dict:
        """The counts as status values, ``dropped_<kind>``, and the last reason."""
        return {
            **{f"dropped_{kind}": n for kind, n in sorted(self.counts.items())},
            "last_drop": self.last_reason,
        }
