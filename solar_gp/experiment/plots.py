"""Figures of the paper's experiments, drawn with matplotlib on the Agg backend (no screen needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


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


def plot_teleop_paths(results: dict, path: str | Path) -> Path:
    """Fig. 4: per case, the commanded path and the traced one in the frozen pass, inducing inputs per model.

    :param results: case name -> :class:`~solar_gp.teleop.TeleopResult` (2-D or 3-D workspaces).
    :param path: where to write the PNG.
    """
    fig = plt.figure(figsize=(4 * len(results), 4))
    for i, (name, result) in enumerate(results.items()):
        last = result.pass_index == result.pass_index.max()
        targets, reached = result.targets[last], result.reached[last]
        three_d = targets.shape[1] == 3
        axis = fig.add_subplot(1, len(results), i + 1, projection="3d" if three_d else None)
        axis.plot(*targets.T, "b-", linewidth=1.2, label="commanded")
        axis.plot(*reached.T, "-", color="tab:orange", linewidth=1.0, label="traced (frozen pass)")
        colours = plt.cm.tab10(np.arange(len(result.inducing_inputs)) % 10)
        for colour, Z in zip(colours, result.inducing_inputs):
            axis.plot(*Z.T, "o", color=colour, markersize=3)
        num_models = len(result.inducing_inputs)
        axis.set_title(
            f"{name}: RMSE {result.pass_rmse[-1] * 1000:.1f} mm, {num_models} model"
            f"{'s' if num_models != 1 else ''}",
            fontsize=9,
        )
        low, high = targets.min(axis=0), targets.max(axis=0)
        margin = 0.5 * (high - low).max()
        for set_limits, lo, hi in zip(
            (axis.set_xlim, axis.set_ylim, getattr(axis, "set_zlim", None)), low, high
        ):
            set_limits(lo - margin, hi + margin)
        if not three_d:
            axis.set_aspect("equal")
        axis.legend(fontsize=7, loc="upper right")
    return _save(fig, path)
