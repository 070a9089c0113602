"""Figures of the paper's experiments, drawn with matplotlib on the Agg backend (no screen needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .records import RunRecord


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
        axis.legend(loc="lower left", fontsize=8)
    top.plot(result.sgpr.Z, np.full(result.sgpr.Z.shape[0], -1.4), "r|", markersize=12)
    colours = plt.cm.tab10(np.arange(result.solar.num_models) % 10)
    for colour, model in zip(colours, result.solar.local_models):
        bottom.plot(model.Z, np.full(model.Z.shape[0], -1.4), "|", color=colour, markersize=12)
    top.set_title(f"Titsias SGPR, {result.sgpr.Z.shape[0]} inducing inputs")
    bottom.set_title(f"SOLAR-GP, {result.solar.num_models} local models (inducing inputs coloured by model)")
    bottom.set_xlabel("x")
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_teleop_paths(records: list[RunRecord], path: str | Path) -> Path:
    """Fig. 4: per record, the commanded path and the traced one in the last pass, inducing inputs per model.

    :param records: run records (2-D or 3-D workspaces), one panel each.
    :param path: where to write the PNG.
    """
    fig = plt.figure(figsize=(4 * len(records), 4))
    for i, record in enumerate(records):
        targets, reached = np.asarray(record.last_pass_targets), np.asarray(record.last_pass_reached)
        inducing = [np.asarray(Z) for Z in record.inducing_inputs]
        three_d = targets.shape[1] == 3
        axis = fig.add_subplot(1, len(records), i + 1, projection="3d" if three_d else None)
        axis.plot(*targets.T, "b-", linewidth=1.2, label="commanded")
        axis.plot(*reached.T, "-", color="tab:orange", linewidth=1.0, label="traced (last pass)")
        colours = plt.cm.tab10(np.arange(len(inducing)) % 10)
        for colour, Z in zip(colours, inducing):
            axis.plot(*Z.T, "o", color=colour, markersize=3)
        num_models = len(inducing)
        axis.set_title(
            f"{record.case}, seed {record.seed}: RMSE {record.pass_rmse[-1] * 1000:.1f} mm, "
            f"{num_models} model{'s' if num_models != 1 else ''}",
            fontsize=9,
        )
        low, high = targets.min(axis=0), targets.max(axis=0)
        margin = 0.5 * (high - low).max()
        setters = (axis.set_xlim, axis.set_ylim, getattr(axis, "set_zlim", None))
        for set_limits, lo, hi in zip(setters, low, high):
            set_limits(lo - margin, hi + margin)
        if not three_d:
            axis.set_aspect("equal")
        axis.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def plot_error_timeline(records: list[RunRecord], rate_hz: float | None, path: str | Path) -> Path:
    """Fig. 5: tracking error against time for each record, a tick at each update and new model.

    :param records: run records, one panel each.
    :param rate_hz: the command rate, to turn steps into seconds; None plots against steps.
    :param path: where to write the PNG.
    """
    scale = 1.0 if rate_hz is None else rate_hz
    fig, axes = plt.subplots(len(records), 1, figsize=(10, 2.6 * len(records)), squeeze=False)
    for axis, record in zip(axes[:, 0], records):
        errors = np.asarray(record.errors) * 1000.0
        seconds = np.arange(errors.size) / scale
        axis.plot(seconds, errors, "-", color="tab:blue", linewidth=0.8, label="tracking error")
        top = errors.max()
        updates = np.asarray(record.update_steps, dtype=int) / scale
        new_models = np.asarray(record.new_model_steps, dtype=int) / scale
        axis.plot(updates, np.full(updates.size, 1.04 * top), "|", color="tab:green", label="update")
        axis.plot(new_models, np.full(new_models.size, 1.1 * top), "v", color="tab:red", label="new model")
        passes = len(record.pass_rmse)
        for p in range(1, passes):
            axis.axvline(p * errors.size / passes / scale, color="0.7", linewidth=0.8)
        rmse = ", ".join(f"{value * 1000:.1f}" for value in record.pass_rmse)
        axis.set_title(
            f"{record.case} / {record.model} / seed {record.seed}: RMSE per pass {rmse} mm", fontsize=9
        )
        axis.set_ylabel("error [mm]")
        axis.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("step" if rate_hz is None else "time [s]")
    return _save(fig, path)
