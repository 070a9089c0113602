"""Figures of the paper's experiments, drawn with matplotlib on the Agg backend (no screen needed).

Conventions of every figure: axes labelled with their units (positions in m, errors in mm, time in s);
the commanded path drawn wide and pale under the traced one; inducing inputs coloured by local model
(the legend says so); pass boundaries marked and named on timelines; a log scale where the errors
shown span more than :data:`LOG_SCALE_DECADES` decades.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from .records import RunRecord

LOG_SCALE_DECADES = 2.0
"""Errors spanning more than this many decades (largest over smallest positive) are drawn on a log axis."""

METRIC_NAMES = {
    "training_rmse": "RMSE over the training passes",
    "first_pass_rmse": "first-pass RMSE",
    "last_train_pass_rmse": "last training pass RMSE",
    "frozen_rmse": "frozen-pass RMSE",
}
"""How axes name the RMSE metrics of a record."""

COMMANDED = {"color": "0.55", "linewidth": 4.0, "alpha": 0.45, "solid_capstyle": "round"}
"""How the commanded path is drawn: wide and pale, so that the traced path shows on top of it."""


def plot_growing_sine(result, path: str | Path) -> Path:
    """Fig. 3: single sparse GP (top) and SOLAR-GP (bottom) on the growing sine, inducing inputs marked.

    :param result: a :class:`~solar_gp.experiment.sine.GrowingSineResult`.
    :param path: where to write the PNG.
    """
    X_test, truth = result.X_test, np.sin(result.X_test)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for axis, name, mean in (
        (top, "SGPR (batch)", result.sgpr.predict(X_test)[0]),
        (bottom, "SOLAR-GP", result.solar.predict(X_test)[0]),
    ):
        axis.plot(result.X, result.Y, ".", color="0.7", markersize=3, label="data")
        axis.plot(X_test, truth, "k--", linewidth=1, label="sin(x)")
        axis.plot(X_test, mean, "b", linewidth=1.5, label=f"{name} (RMSE {result.rmse[name]:.3f})")
        axis.set_ylabel("y")
    top.plot(
        result.sgpr.Z, np.full(result.sgpr.Z.shape[0], -1.4), "r|", markersize=12, label="inducing inputs"
    )
    for k, (colour, model) in enumerate(
        zip(_model_colours(result.solar.num_models), result.solar.local_models)
    ):
        label = "inducing inputs (colour = local model)" if k == 0 else None
        bottom.plot(model.Z, np.full(model.Z.shape[0], -1.4), "|", color=colour, markersize=12, label=label)
    for axis in (top, bottom):
        axis.legend(loc="lower left", fontsize=8)
    top.set_title(f"Titsias SGPR, {result.sgpr.Z.shape[0]} inducing inputs")
    bottom.set_title(f"SOLAR-GP, {result.solar.num_models} local models")
    bottom.set_xlabel("x")
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_teleop_paths(records: list[RunRecord], path: str | Path) -> Path:
    """Fig. 4: per record, the commanded path, the path traced in the last pass, and the inducing
    inputs of each local model (one colour per model).

    :param records: run records (2-D or 3-D workspaces), one panel each.
    :param path: where to write the PNG.
    """
    fig = plt.figure(figsize=(4.4 * len(records), 4.4))
    for i, record in enumerate(records):
        targets, reached = np.asarray(record.last_pass_targets), np.asarray(record.last_pass_reached)
        inducing = [np.asarray(Z) for Z in record.inducing_inputs]
        three_d = targets.shape[1] == 3
        axis = fig.add_subplot(1, len(records), i + 1, projection="3d" if three_d else None)
        axis.plot(*targets.T, "-", label="commanded", **COMMANDED)
        axis.plot(*reached.T, "-", color="tab:blue", linewidth=1.0, label="traced (last pass)")
        for k, (colour, Z) in enumerate(zip(_model_colours(len(inducing)), inducing)):
            label = "inducing inputs\n(colour = local model)" if k == 0 else None
            axis.plot(*Z.T, "o", color=colour, markersize=3, label=label)
        num_models = len(inducing)
        axis.set_title(
            f"{record.case} / {record.model}, seed {record.seed}\nlast pass RMSE "
            f"{record.pass_rmse[-1] * 1000:.2f} mm, {num_models} model{'s' if num_models != 1 else ''}",
            fontsize=9,
        )
        low, high = targets.min(axis=0), targets.max(axis=0)
        margin = 0.5 * (high - low).max()
        setters = (axis.set_xlim, axis.set_ylim, getattr(axis, "set_zlim", None))
        for set_limits, lo, hi in zip(setters, low, high):
            set_limits(lo - margin, hi + margin)
        axis.set_xlabel("x [m]", fontsize=8)
        axis.set_ylabel("y [m]", fontsize=8)
        axes = [axis.xaxis, axis.yaxis]
        if three_d:
            axis.set_zlabel("z [m]", fontsize=8)
            axes.append(axis.zaxis)
        else:
            axis.set_aspect("equal")
        for each in axes:
            each.set_major_locator(MaxNLocator(4))
        axis.tick_params(labelsize=7)
        axis.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def pass_names(record: RunRecord) -> list[str]:
    """The name of each pass of ``record``: ``training pass 1``, ..., and ``frozen pass`` last if it ran."""
    passes = len(record.pass_rmse)
    frozen = record.config.loop.frozen_pass and passes > record.config.loop.num_train_passes
    names = [f"training pass {p + 1}" for p in range(passes - int(frozen))]
    return names + (["frozen pass"] if frozen else [])


def plot_error_timeline(records: list[RunRecord], rate_hz: float | None, path: str | Path) -> Path:
    """Fig. 5: tracking error against time for each record, a tick at each update and new model, each
    pass's boundary marked and named.

    :param records: run records, one panel each.
    :param rate_hz: the command rate, to turn steps into seconds; None plots against steps.
    :param path: where to write the PNG.
    """
    scale = 1.0 if rate_hz is None else rate_hz
    fig, axes = plt.subplots(len(records), 1, figsize=(10, 2.8 * len(records)), squeeze=False)
    for axis, record in zip(axes[:, 0], records):
        errors = np.asarray(record.errors) * 1000.0
        seconds = np.arange(errors.size) / scale
        axis.plot(seconds, errors, "-", color="tab:blue", linewidth=0.8, label="tracking error")
        log = _spans_decades(errors)
        if log:
            axis.set_yscale("log")
        top = errors.max()
        update_height, model_height = top * np.array([1.3, 1.8] if log else [1.04, 1.1])
        updates = np.asarray(record.update_steps, dtype=int) / scale
        new_models = np.asarray(record.new_model_steps, dtype=int) / scale
        axis.plot(updates, np.full(updates.size, update_height), "|", color="tab:green", label="update")
        axis.plot(new_models, np.full(new_models.size, model_height), "v", color="tab:red", label="new model")
        names = pass_names(record)
        steps_per_pass = errors.size / len(names)
        for p, (name, value) in enumerate(zip(names, record.pass_rmse)):
            if p:
                axis.axvline(p * steps_per_pass / scale, color="0.5", linewidth=0.8, linestyle="--")
            axis.text(
                (p + 0.5) * steps_per_pass / scale,
                1.0,
                f"{name}\nRMSE {value * 1000:.2f} mm",
                transform=axis.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=7,
            )
        axis.set_title(f"{record.case} / {record.model} / seed {record.seed}", fontsize=9, pad=22)
        axis.set_ylabel("error [mm]")
        axis.set_xlim(0, errors.size / scale)
        axis.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("step" if rate_hz is None else "time [s]")
    return _save(fig, path)


def plot_sensitivity(records: list[RunRecord], path: str | Path, *, metric: str = "training_rmse") -> Path:
    """Fig. 6: (a) inducing inputs per model and (b) w_gen against the mean RMSE of the runs that had
    them, every run as a dot.

    Each repeat (seed) gives one mean per value, over the other setting; the curve is the mean of
    those over the repeats and its bars their spread (one standard deviation over the repeats).

    :param records: SOLAR-GP runs of a sweep over ``num_inducing`` and ``w_gen`` (a grid's records).
    :param path: where to write the PNG.
    :param metric: the RMSE of each run, a key of :meth:`~.records.RunRecord.metrics`.
    :raises ValueError: if a record lacks ``metric``, or gives no ``num_inducing`` or ``w_gen``.
    """
    rows = []
    for record in records:
        params, value = record.model_config.params, record.metrics().get(metric)
        if value is None:
            raise ValueError(f"record {record.relative_path} has no metric {metric!r}")
        missing = [name for name in ("num_inducing", "w_gen") if name not in params]
        if missing:
            raise ValueError(
                f"record {record.relative_path}: its model sets no {missing} (a sensitivity sweep does)"
            )
        rows.append((params["num_inducing"], params["w_gen"], record.seed, value * 1000.0))
    data = np.array(rows, dtype=float)
    seeds = np.unique(data[:, 2])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for axis, column, name in zip(axes, (0, 1), ("(a) inducing inputs per local model", "(b) w_gen")):
        values = np.unique(data[:, column])
        by_repeat = np.array(
            [
                [_mean_or_nan(data[(data[:, column] == v) & (data[:, 2] == seed), 3]) for seed in seeds]
                for v in values
            ]
        )  # [values, repeats]: each repeat's mean over the other setting (NaN where a repeat has none)
        means, spread = np.nanmean(by_repeat, axis=1), np.nanstd(by_repeat, axis=1)
        axis.plot(data[:, column], data[:, 3], ".", color="0.6", markersize=4, label="one run")
        axis.errorbar(
            values,
            means,
            yerr=spread,
            fmt="o-",
            color="tab:blue",
            capsize=3,
            label="mean (1 std over repeats)",
        )
        best = values[np.argmin(means)]
        axis.axvline(best, color="tab:red", linewidth=0.8, linestyle=":", label=f"lowest mean: {best:g}")
        if _spans_decades(data[:, 3]):
            axis.set_yscale("log")
        axis.set_xlabel(name)
        axis.set_ylabel(f"{METRIC_NAMES.get(metric, metric.replace('_', ' '))} [mm]")
        axis.set_title(f"mean over the other setting; {seeds.size} repeat(s)", fontsize=9)
        axis.legend(fontsize=7)
    return _save(fig, path)


def _mean_or_nan(values: np.ndarray) -> float:
    """The mean of ``values``, NaN for none."""
    return float(values.mean()) if values.size else float("nan")


def plot_setpoint_convergence(records: list[RunRecord], path: str | Path) -> Path:
    """Fig. 7 (top): the distance to the one goal against the prediction iteration, one line per record.

    :param records: runs of a setpoint case (every waypoint the same goal).
    :param path: where to write the PNG.
    """
    fig, axis = plt.subplots(figsize=(7, 4))
    errors = []
    for record in records:
        error = np.asarray(record.errors) * 1000.0
        errors.append(error)
        axis.plot(
            np.arange(1, error.size + 1),
            error,
            "-",
            linewidth=1.0,
            label=f"{record.model}, seed {record.seed}",
        )
    if errors and _spans_decades(np.concatenate(errors)):
        axis.set_yscale("log")
    axis.set_xlabel("iteration (one prediction, move and update per iteration)")
    axis.set_ylabel("distance to the goal [mm]")
    axis.set_title(f"setpoint control: {records[0].case}" if records else "setpoint control", fontsize=9)
    axis.legend(fontsize=7)
    return _save(fig, path)


def _model_colours(count: int) -> np.ndarray:
    """One colour per local model (cycling through ten)."""
    return plt.cm.tab10(np.arange(count) % 10)


def _spans_decades(values: np.ndarray) -> bool:
    """Whether the positive ``values`` span more than :data:`LOG_SCALE_DECADES` decades."""
    positive = np.asarray(values)[np.asarray(values) > 0]
    return positive.size > 1 and np.log10(positive.max() / positive.min()) > LOG_SCALE_DECADES
