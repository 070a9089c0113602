"""Progress of long work on stderr: a tqdm bar on a terminal, a plain line every few seconds otherwise.

The library reports what it does through :mod:`logging`; this module is for the command line and the
experiment runners, which show it. :func:`progress_bar` is a ``tqdm`` bar either way; :class:`LoopProgress`
moves one from the teleoperation loop's log records, so the loop needs no callback.
"""

from __future__ import annotations

import logging
import sys
from typing import TextIO

from tqdm import tqdm

PLAIN_INTERVAL_SECONDS = 5.0
"""Seconds between two progress lines when stderr is not a terminal (a log file, CI)."""

LOOP_LOGGER = "solar_gp.teleop.loop"
"""The logger whose update records :class:`LoopProgress` counts steps by."""


class _Lines:
    """A file for tqdm that writes each refresh as its own line (no carriage returns)."""

    def __init__(self, stream: TextIO):
        self.stream = stream

    def write(self, text: str) -> None:
        text = text.strip("\r\n")
        if text.strip():
            self.stream.write(text + "\n")

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(
    *, total: int | None, desc: str, unit: str, enabled: bool = True, stream: TextIO | None = None
) -> tqdm:
    """A progress bar on ``stream`` (stderr by default): tqdm's bar on a terminal, else plain lines.

    :param total: the number of units of the whole work, None if unknown.
    :param desc: what is being done, shown in front.
    :param unit: the name of one unit (``"run"``, ``"step"``).
    :param enabled: False for a bar that shows nothing.
    """
    stream = sys.stderr if stream is None else stream
    if stream.isatty():
        return tqdm(total=total, desc=desc, unit=unit, file=stream, leave=False, disable=not enabled)
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        file=_Lines(stream),
        mininterval=PLAIN_INTERVAL_SECONDS,
        maxinterval=PLAIN_INTERVAL_SECONDS,
        miniters=1,
        bar_format="{desc}: {n_fmt}/{total_fmt} {unit}s [{elapsed} elapsed, {remaining} to go]",
        disable=not enabled,
    )


class LoopProgress(logging.Handler):
    """Moves a progress bar to the step of each update the teleoperation loop logs.

    Use as a context manager around :func:`solar_gp.experiment.runner.run_case`; the loop's DEBUG
    records are only counted here, other handlers still filter them by their own levels.

    :param bar: the bar to move, its total the run's number of steps.
    """

    def __init__(self, bar: tqdm):
        super().__init__(logging.DEBUG)
        self.bar = bar
        self._logger = logging.getLogger(LOOP_LOGGER)
        self._level = self._logger.level

    def emit(self, record: logging.LogRecord) -> None:
        if record.msg.startswith("update at step") and record.args:
            self.bar.update(int(record.args[0]) + 1 - self.bar.n)

    def __enter__(self) -> LoopProgress:
        self._logger.addHandler(self)
        if not self._logger.isEnabledFor(logging.DEBUG):
            self._logger.setLevel(logging.DEBUG)
        return self

    def __exit__(self, exc_type, *exc_info) -> None:
        self._logger.removeHandler(self)
        self._logger.setLevel(self._level)
        if exc_type is None and self.bar.total is not None:
            self.bar.update(self.bar.total - self.bar.n)  # the frozen pass has no updates to log
        self.bar.close()
