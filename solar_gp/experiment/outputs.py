"""The output directory of one run of a case (``solar-gp run --out DIR``; see docs/results.md).

::

    DIR/config.yaml          the resolved config (defaults filled in, the seeds that ran)
    DIR/metrics.json         per seed: RMSE per pass, first-pass and frozen RMSE, models, median times
    DIR/trace_seed<k>.csv    per step: pass, target, reached position, error, models, update marks
    DIR/model_seed<k>.npz    the trained model (docs/file-format.md), for models that can be saved
    DIR/paths.png            commanded and traced paths of the last pass, one panel per seed
    DIR/timeline.png         tracking error against time, updates and new models marked, per seed
    DIR/checkpoint/          while a checkpointed run is under way: its last checkpoint
"""

from __future__ import annotations

import csv
import json
import logging
import math
import shutil
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..teleop import TeleopResult
from ..teleop.loop import Checkpoint, LoopState
from .config import load_config, to_mapping
from .plots import plot_error_timeline, plot_teleop_paths
from .records import RunRecord
from .runner import MODELS, TeleopConfig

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

CHECKPOINT = "checkpoint"
"""The subdirectory of a run's directory that holds its last checkpoint."""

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
        shutil.rmtree(out / CHECKPOINT, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_config(out: Path, config: TeleopConfig) -> Path:
    """``out/config.yaml``: the resolved ``config``, every key written, loadable by ``load_config``."""
    path = Path(out) / "config.yaml"
    path.write_text(yaml.safe_dump(json.loads(json.dumps(to_mapping(config))), sort_keys=False))
    return path


def checkpoints(out: Path, seed: int, every: int) -> Checkpoint:
    """Checkpoints of a run of ``seed`` into ``out/checkpoint``, every ``every`` training steps.

    Each writes the model (``model_step<k>.npz``, docs/file-format.md), then ``checkpoint.json`` (the
    seed, the interval, the model's file and the :class:`~solar_gp.teleop.loop.LoopState`) by an
    atomic rename, then removes the previous model file: whenever the run is killed, ``checkpoint.json``
    names a complete model of the same step.
    """
    directory = Path(out) / CHECKPOINT
    directory.mkdir(parents=True, exist_ok=True)

    def write(state: LoopState, model) -> None:
        name = f"model_step{state.step}.npz"
        model.save(directory / name)
        document = {"seed": seed, "every": every, "model_file": name, "state": _state_json(state)}
        partial = directory / "checkpoint.json.partial"
        partial.write_text(json.dumps(document))
        partial.replace(directory / "checkpoint.json")
        for old in directory.glob("model_step*.npz"):
            if old.name != name:
                old.unlink()
        logger.info("checkpoint at step %d in %s", state.step, directory)

    return Checkpoint(every, write)


def read_checkpoint(out: Path) -> tuple[TeleopConfig, int, int, LoopState, object]:
    """``(config, seed, every, state, model)`` of the last checkpoint of the run in ``out``.

    :raises ValueError: naming the file, when ``out`` holds no checkpoint or a damaged one.
    """
    out = Path(out)
    path = out / CHECKPOINT / "checkpoint.json"
    if not path.is_file():
        raise ValueError(f"{out} holds no checkpoint ({path} is missing): nothing to resume")
    config = load_config(TeleopConfig, out / "config.yaml")
    model_class = MODELS.get(config.model.kind)
    if not hasattr(model_class, "load"):
        raise ValueError(
            f"{out / 'config.yaml'}: a {config.model.kind!r} model has no file format to resume from"
        )
    try:
        document = json.loads(path.read_text())
        state = _state_of(document["state"])
        seed, every, name = int(document["seed"]), int(document["every"]), str(document["model_file"])
    except (ValueError, KeyError, TypeError) as err:  # json.JSONDecodeError is a ValueError
        raise ValueError(f"{path}: not a valid checkpoint: {err}") from None
    return config, seed, every, state, model_class.load(out / CHECKPOINT / name)


def remove_checkpoint(out: Path) -> None:
    """Remove the checkpoint of a finished run."""
    shutil.rmtree(Path(out) / CHECKPOINT, ignore_errors=True)


def _state_json(state: LoopState) -> dict:
    return {
        f.name: value.tolist() if isinstance(value, np.ndarray) else value
        for f in fields(LoopState)
        for value in [getattr(state, f.name)]
    }


def _state_of(document: dict) -> LoopState:
    names = [f.name for f in fields(LoopState)]
    if set(document) != set(names):
        raise ValueError(f"the loop state must hold exactly {names}")
    step = int(document["step"])
    return LoopState(
        step=step,
        q=np.array(document["q"], dtype=float),
        joint_commands=np.array(document["joint_commands"], dtype=float).reshape(step, -1),
        predict_seconds=np.array(document["predict_seconds"], dtype=float),
        num_models=np.array(document["num_models"], dtype=int),
        update_steps=tuple(int(k) for k in document["update_steps"]),
        update_seconds=tuple(float(t) for t in document["update_seconds"]),
        failed_update_steps=tuple(int(k) for k in document["failed_update_steps"]),
        new_model_steps=tuple(int(k) for k in document["new_model_steps"]),
        model_count=int(document["model_count"]),
        rng_state=dict(document["rng_state"]),
    )


def write_run_outputs(out: Path, config: TeleopConfig, runs: list[SeedRun]) -> list[Path]:
    """Write the outputs of ``runs`` (seeds of ``config``) into the directory ``out``; the paths written."""
    out = Path(out)
    config = replace(config, seeds=tuple(run.seed for run in runs))
    written = [write_config(out, config)]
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
                "rmse_per_pass": [json_number(value) for value in run.result.pass_rmse.tolist()],
                **{name: json_number(summary[name]) for name in METRICS},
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


def json_number(value: float) -> float | None:
    """``value``, or None (JSON null) where it is NaN: a figure that does not apply to the run."""
    return None if isinstance(value, float) and math.isnan(value) else value
