"""The output directory of one run of a case (``solar-gp run --out DIR``; see docs/results.md).

::

    DIR/config.yaml          the resolved config (defaults filled in, the seeds that ran)
    DIR/metrics.json         per seed: RMSE per pass, first-pass and frozen RMSE, models, median times
    DIR/trace_seed<k>.csv    per step: pass, target, reached position, error, models, update marks
    DIR/model_seed<k>.npz    the trained model (docs/file-format.md), for models that can be saved
    DIR/paths.png            commanded and traced paths of the last pass, one panel per seed
    DIR/timeline.png         tracking error against time, updates and new models marked, per seed
"""

from __future__ import annotations

import csv
import json
import logging
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from ..teleop import TeleopResult
from .config import to_mapping
from .plots import plot_error_timeline, plot_teleop_paths
from .records import RunRecord
from .runner import TeleopConfig

logger = logging.getLogger(__name__)

OUTPUT_PATTERNS = (
    "config.yaml",
    "metrics.json",
    "trace_seed*.csv",
    "model_seed*.npz",
    "paths.png",
    "timeline.png",
)
"""The files a run writes (and, with ``force``, replaces) in its directory."""

METRICS = (
    "first_pass_rmse",
    "frozen_rmse",
    "num_models",
    "median_update_seconds",
    "median_predict_seconds",
)
"""The figures of each seed in ``metrics.json``, beside ``rmse_per_pass``."""


@dataclass(frozen=True)
class SeedRun:
    """One seed's run of the case: what the loop measured and the model it trained."""

    seed: int
    result: TeleopResult
    model: Any


def prepare_directory(out: str | Path, *, force: bool = False) -> Path:
    """``out``, created if needed, ready for a run's outputs.

    :param force: replace the run outputs of an earlier run in ``out`` (other files are kept).
    :raises ValueError: when ``out`` is a file, or a non-empty directory and ``force`` is not set.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output directory {str(out)!r} is a file")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise ValueError(
                f"output directory {str(out)!r} is not empty: choose another or pass --force to replace "
                "its run outputs"
            )
        for pattern in OUTPUT_PATTERNS:
            for path in out.glob(pattern):
                path.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_run_outputs(out: Path, config: TeleopConfig, runs: list[SeedRun]) -> list[Path]:
    """Write the outputs of ``runs`` (seeds of ``config``) into the directory ``out``; the paths written."""
    out = Path(out)
    config = replace(config, seeds=tuple(run.seed for run in runs))
    written = [out / "config.yaml"]
    written[0].write_text(yaml.safe_dump(json.loads(json.dumps(to_mapping(config))), sort_keys=False))
    metrics = {"case": config.name, "model": config.model.name, "seeds": []}
    for run in runs:
        written.append(_write_trace(out / f"trace_seed{run.seed}.csv", run.result))
        model_file = None
        if hasattr(run.model, "save"):
            model_file = f"model_seed{run.seed}.npz"
            run.model.save(out / model_file)
            written.append(out / model_file)
        else:
            logger.warning(
                "a %s cannot be saved: no model file for seed %d", type(run.model).__name__, run.seed
            )
        summary = run.result.summary()
        metrics["seeds"].append(
            {
                "seed": run.seed,
                "rmse_per_pass": [_json_number(value) for value in run.result.pass_rmse.tolist()],
                **{name: _json_number(summary[name]) for name in METRICS},
                "model_file": model_file,
            }
        )
    written.append(out / "metrics.json")
    written[-1].write_text(json.dumps(metrics, indent=2, allow_nan=False))
    records = [RunRecord.from_result(config, config.model, run.seed, run.result) for run in runs]
    written.append(plot_teleop_paths(records, out / "paths.png"))
    written.append(plot_error_timeline(records, config.loop.rate_hz, out / "timeline.png"))
    return written


def _write_trace(path: Path, result: TeleopResult) -> Path:
    """One row per step: step, pass, target and reached coordinates, error [m], models, update marks."""
    axes = "xyz"[: result.targets.shape[1]]
    updated = set(result.update_steps.tolist())
    failed = set(result.failed_update_steps.tolist())
    opened = set(result.new_model_steps.tolist())
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            [
                "step",
                "pass",
                *(f"target_{a}" for a in axes),
                *(f"reached_{a}" for a in axes),
                "error",
                "models",
                "update",
                "failed_update",
                "new_model",
            ]
        )
        for step in range(result.errors.size):
            writer.writerow(
                [
                    step,
                    int(result.pass_index[step]),
                    *result.targets[step].tolist(),
                    *result.reached[step].tolist(),
                    float(result.errors[step]),
                    int(result.num_models[step]),
                    int(step in updated),
                    int(step in failed),
                    int(step in opened),
                ]
            )
    return path


def _json_number(value: float) -> float | None:
    """``value``, or None (JSON null) where it is NaN: a figure that does not apply to the run."""
    return None if isinstance(value, float) and math.isnan(value) else value
