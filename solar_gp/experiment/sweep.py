"""Runs of many (case, model, seed) triples with a resumable result store, and their summary table.

Each finished run is written as JSON (its resolved config and the loop's summary) under
``out/<case>/<model>_seed<k>.json``; a run whose file exists with the same case and model config is
not run again, so an interrupted reproduction resumes where it stopped, and a run whose config has
changed since it was stored is run afresh.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import joblib
import numpy as np

from .config import to_mapping
from .runner import ModelConfig, TeleopConfig, run_case

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Run:
    """One (case, model, seed) triple of a reproduction."""

    case: TeleopConfig
    model: ModelConfig
    seed: int

    def path(self, out: Path) -> Path:
        """Where this run's result lives."""
        return Path(out) / self.case.name / f"{self.model.name}_seed{self.seed}.json"

    def configs(self) -> dict:
        """The case and model configs as stored in this run's record (JSON types)."""
        return json.loads(
            json.dumps({"config": to_mapping(self.case), "model_config": to_mapping(self.model)})
        )

    def is_stored(self, out: Path) -> bool:
        """Whether ``out`` holds this run's result, made with this run's case and model configs."""
        path = self.path(out)
        if not path.exists():
            return False
        record = json.loads(path.read_text())
        stored = {key: record.get(key) for key in ("config", "model_config")}
        if stored != self.configs():
            logger.info("%s was stored with another config: running it again", path)
            return False
        return True


def runs_of(cases: list[TeleopConfig], *, with_baselines: bool = True) -> list[Run]:
    """Every (case, model, seed): the case's own model, then its baselines, over their seeds."""
    return [
        Run(case, model, seed)
        for case in cases
        for model in (case.model, *(case.baselines if with_baselines else ()))
        for seed in (model.seeds if model.seeds is not None else case.seeds)
    ]


def execute(run: Run, out: Path) -> dict:
    """Run one triple, write its JSON (summary, per-pass RMSE, config) and return the record."""
    result = run_case(run.case, run.seed, run.model)
    frozen = result.pass_index == result.pass_index.max()
    record = {
        "case": run.case.name,
        "model": run.model.name,
        "seed": run.seed,
        "summary": result.summary(),
        "pass_rmse": result.pass_rmse.tolist(),
        "last_pass": {"targets": result.targets[frozen].tolist(), "reached": result.reached[frozen].tolist()},
        "inducing_inputs": [Z.tolist() for Z in result.inducing_inputs],
        **run.configs(),
    }
    path = run.path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2))
    logger.info(
        "%s / %s / seed %d: frozen RMSE %.4f m",
        run.case.name,
        run.model.name,
        run.seed,
        result.summary()["frozen_rmse"],
    )
    return record


def execute_all(runs: list[Run], out: Path, *, n_jobs: int = 1, force: bool = False) -> list[dict]:
    """Run what is not stored yet with its current config (everything with ``force``), in ``n_jobs``
    processes; all records."""
    todo = [run for run in runs if force or not run.is_stored(out)]
    logger.info("%d of %d runs to do (%d stored)", len(todo), len(runs), len(runs) - len(todo))
    joblib.Parallel(n_jobs=n_jobs)(joblib.delayed(execute)(run, out) for run in todo)
    return [json.loads(run.path(out).read_text()) for run in runs]


def summarize(records: list[dict]) -> dict:
    """Mean and spread over seeds of each (case, model): {(case, model): {metric: (mean, std)}}."""
    grouped: dict[tuple[str, str], list[dict]] = {}
    for record in records:
        grouped.setdefault((record["case"], record["model"]), []).append(record["summary"])
    table = {}
    for key, summaries in grouped.items():
        table[key] = {
            metric: (float(np.mean(values)), float(np.std(values)))
            for metric in summaries[0]
            for values in [[s[metric] for s in summaries]]
        }
        table[key]["seeds"] = (len(summaries), 0.0)
    return table
