"""Runs of many (case, model, seed) triples with a resumable result store, and their summary table.

Each finished run is written as JSON (its resolved config and the loop's summary) under
``out/<case>/<model>_seed<k>.json``; a run whose file exists with the same case and model config is
not run again, so an interrupted reproduction resumes where it stopped, and a run whose config has
changed since it was stored is run afresh. Runs execute in local processes (joblib) or, given a
scheduler's address, on a Dask distributed cluster; either way the calling process writes every
record as it arrives, so workers need no access to the store.
"""

from __future__ import annotations

import abc
import contextlib
import itertools
import json
import logging
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import joblib
import numpy as np
from tqdm import tqdm

from .config import to_mapping
from .runner import ModelConfig, TeleopConfig, run_case

logger = logging.getLogger(__name__)


class StoredRun(abc.ABC):
    """A run kind of the result store: where its record lives, the configs that made it, how to run it.

    A record is a JSON mapping holding at least ``case``, ``model`` and ``seed`` (its :meth:`key`) and
    the ``config`` and ``model_config`` of :meth:`configs`.
    """

    @abc.abstractmethod
    def key(self) -> tuple[str, str, int]:
        """``(case, model label, seed)``: the record lives at ``out/<case>/<label>_seed<k>.json``."""

    @abc.abstractmethod
    def configs(self) -> dict:
        """``{"config": ..., "model_config": ...}`` as stored in this run's record (JSON types)."""

    @abc.abstractmethod
    def execute(self) -> dict:
        """Run it; its record."""

    def path(self, out: Path) -> Path:
        """Where this run's result lives."""
        case, label, seed = self.key()
        return Path(out) / case / f"{label}_seed{seed}.json"

    def stored_record(self, out: Path) -> dict | None:
        """This run's record in ``out`` if it was made with this run's case and model configs, else None."""
        path = self.path(out)
        if not path.exists():
            return None
        record = json.loads(path.read_text())
        stored = {key: record.get(key) for key in ("config", "model_config")}
        if stored != self.configs():
            logger.info("%s was stored with another config: running it again", path)
            return None
        return record


@dataclass(frozen=True)
class Run(StoredRun):
    """One (case, model, seed) triple of a reproduction."""

    case: TeleopConfig
    model: ModelConfig
    seed: int

    def key(self) -> tuple[str, str, int]:
        return self.case.name, self.model.name, self.seed

    def configs(self) -> dict:
        return json.loads(
            json.dumps({"config": to_mapping(self.case), "model_config": to_mapping(self.model)})
        )

    def execute(self) -> dict:
        return execute(self)


def load_records(out: Path) -> list[dict]:
    """Every record stored in the result store ``out`` (``<case>/<model>_seed<k>.json``), sorted by
    (case, model, seed).

    :raises ValueError: when ``out`` is not a directory or holds no record.
    """
    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"result store {str(out)!r} is not a directory")
    records = [json.loads(path.read_text()) for path in sorted(out.glob("*/*.json"))]
    if not records:
        raise ValueError(f"result store {str(out)!r} holds no record (<case>/<model>_seed<k>.json)")
    return sorted(records, key=lambda record: (record["case"], record["model"], record["seed"]))


def runs_of(cases: list[TeleopConfig], *, with_baselines: bool = True) -> list[Run]:
    """Every (case, model, seed): the case's own model, then its baselines, over their seeds."""
    return [
        Run(case, model, seed)
        for case in cases
        for model in (case.model, *(case.baselines if with_baselines else ()))
        for seed in (model.seeds if model.seeds is not None else case.seeds)
    ]


def grid_runs(
    cases: list[TeleopConfig], grid: Mapping[str, Sequence[Any]], seeds: Sequence[int] | None = None
) -> list[Run]:
    """Every case's own model at every combination of ``grid``, over ``seeds`` (default: the case's).

    :param grid: keyword arguments of the model and the values each takes, e.g.
        ``{"w_gen": [0.8, 0.98], "weighting": ["nearest", "precision"]}``; empty for the case's model.
    :returns: runs whose model is labelled ``<name>[key=value,...]`` (the case's model name alone for an
        empty grid).
    """
    for key, values in grid.items():
        if isinstance(values, str) or not isinstance(values, Sequence) or len(values) == 0:
            raise ValueError(f"grid values of {key!r} must be a non-empty list, got {values!r}")
    runs = []
    for case in cases:
        for combination in itertools.product(*grid.values()):
            setting = dict(zip(grid, combination))
            label = setting_label(case.model.name, setting)
            model = replace(case.model, params={**case.model.params, **setting}, label=label)
            runs += [Run(case, model, seed) for seed in (case.seeds if seeds is None else seeds)]
    return runs


def setting_label(name: str, setting: Mapping[str, Any]) -> str:
    """How a store labels the model ``name`` at ``setting``: ``name`` alone, or ``name[key=value,...]``."""
    if not setting:
        return name
    return name + "[" + ",".join(f"{key}={value}" for key, value in setting.items()) + "]"


def execute(run: Run) -> dict:
    """Run one triple; its record (summary, per-pass RMSE, per-step errors, the steps of updates and
    update durations, the steps of new models, the frozen pass, inducing inputs, configs)."""
    result = run_case(run.case, run.seed, run.model)
    frozen = result.pass_index == result.pass_index.max()
    return {
        "case": run.case.name,
        "model": run.model.name,
        "seed": run.seed,
        "summary": result.summary(),
        "pass_rmse": result.pass_rmse.tolist(),
        "errors": result.errors.tolist(),
        "update_steps": result.update_steps.tolist(),
        "update_seconds": result.update_seconds.tolist(),
        "new_model_steps": result.new_model_steps.tolist(),
        "last_pass": {"targets": result.targets[frozen].tolist(), "reached": result.reached[frozen].tolist()},
        "inducing_inputs": [Z.tolist() for Z in result.inducing_inputs],
        **run.configs(),
    }


def execute_all(
    runs: Sequence[StoredRun],
    out: Path,
    *,
    n_jobs: int = 1,
    force: bool = False,
    scheduler: str | None = None,
    progress: bool = False,
) -> list[dict]:
    """Run what is not stored yet with its current config (everything with ``force``); all records.

    :param n_jobs: local processes (joblib); ignored with ``scheduler``.
    :param scheduler: address of a Dask distributed scheduler (``"tcp://host:8786"``) to run on its
        workers instead (needs the ``dask`` extra: ``pip install "solar_gp[dask]"``).
    :param progress: show a progress bar (tqdm, on a terminal only).
    """
    records = {}  # path -> record
    todo = []
    for run in runs:
        record = None if force else run.stored_record(out)
        if record is None:
            todo.append(run)
        else:
            records[run.path(out)] = record
    logger.info("%d of %d runs to do (%d stored)", len(todo), len(runs), len(runs) - len(todo))
    with _backend(scheduler):
        results = joblib.Parallel(n_jobs=-1 if scheduler else n_jobs, return_as="generator_unordered")(
            joblib.delayed(_indexed)(i, run) for i, run in enumerate(todo)
        )
        for i, record in tqdm(results, total=len(todo), disable=None if progress else True, unit="run"):
            _store(todo[i], record, out)
            records[todo[i].path(out)] = record
    return [records[run.path(out)] for run in runs]


def _indexed(index: int, run: StoredRun) -> tuple[int, dict]:
    """``(index, run.execute())``: results arrive out of order."""
    return index, run.execute()


def _store(run: StoredRun, record: dict, out: Path) -> None:
    """Write ``record`` as the run's file, atomically (an interrupted write leaves no partial file)."""
    path = run.path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(record, indent=2))
    partial.replace(path)
    logger.info("%s / %s / seed %d: stored", *run.key())


@contextlib.contextmanager
def _backend(scheduler: str | None) -> Iterator[None]:
    """Local joblib processes, or joblib's Dask backend on the cluster of ``scheduler``."""
    if scheduler is None:
        yield
        return
    try:
        from distributed import Client
    except ImportError:
        raise ValueError(
            'running on a Dask scheduler needs the dask extra: pip install "solar_gp[dask]"'
        ) from None
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as err:
        raise ValueError(f"cannot reach the Dask scheduler at {scheduler!r}: {err}") from None
    with client, joblib.parallel_config(backend="dask"):
        yield


def summarize(records: list[dict]) -> dict:
    """Mean and spread over seeds of each (case, model): {(case, model): {metric: (mean, std)}}.

    A metric is summarised where every record of the group has it (records stored by an older
    version of the package may lack newer ones).
    """
    grouped: dict[tuple[str, str], list[dict]] = {}
    for record in records:
        grouped.setdefault((record["case"], record["model"]), []).append(record["summary"])
    table = {}
    for key, summaries in grouped.items():
        table[key] = {
            metric: (float(np.mean(values)), float(np.std(values)))
            for metric in summaries[0]
            if all(metric in summary for summary in summaries)
            for values in [[s[metric] for s in summaries]]
        }
        table[key]["seeds"] = (len(summaries), 0.0)
    return table
