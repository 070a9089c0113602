"""The "mean (std)" cells of the summary tables that the command line and the paper runners print."""

from __future__ import annotations

from collections.abc import Mapping

MISSING = "-"
"""What a cell shows for a metric no run recorded."""


def mean_std(value: tuple[float, float] | None, *, scale: float = 1.0, digits: int = 2) -> str:
    """``"mean (std)"`` of one summarised metric, each multiplied by ``scale``; :data:`MISSING` for None.

    :param value: ``(mean, std)`` over seeds, as :func:`solar_gp.experiment.sweep.summarize` gives it.
    :param scale: e.g. ``1e3`` to print metres as millimetres.
    :param digits: decimals of both numbers.
    """
    if value is None:
        return MISSING
    mean, std = value
    return f"{mean * scale:.{digits}f} ({std * scale:.{digits}f})"


def summary_cell(
    table: Mapping[tuple[str, str], Mapping[str, tuple[float, float]]],
    key: tuple[str, str],
    metric: str,
    *,
    scale: float = 1.0,
    digits: int = 2,
) -> str:
    """:func:`mean_std` of ``metric`` in the row ``key = (case, model)`` of a summary table, if there.

    :param table: ``{(case, model): {metric: (mean, std)}}``, as :func:`~solar_gp.experiment.sweep.summarize`
        returns it.
    """
    return mean_std(table.get(key, {}).get(metric), scale=scale, digits=digits)
