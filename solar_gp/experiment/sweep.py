"""Runs of many (case, model, seed) triples with a resumable result store, and their summary table.

Each finished run is written as a :class:`~.records.RunRecord` (JSON: its configs, the loop's summary
and traces) under ``out/<case>/<model>_seed<k>.json``; a run whose record exists with the same case and
model config is not run again, so an interrupted reproduction resumes where it stopped, and a run
whose config has changed since it was stored is run afresh. A damaged record (not a valid record of
that run) is named in a warning, moved aside to ``<name>.damaged`` and run again. Runs execute in
local processes (joblib's loky workers, which exit when the sweep's process dies, even by SIGKILL) or,
given a scheduler's address, on a Dask distributed cluster; either way the calling process writes
every record as it arrives, so workers need no access to the store. Other run kinds (the scenario
suite's, :mod:`.scenarios`) share the store by subclassing :class:`StoredRun`. See docs/results.md.
"""

from __future__ import annotations

import abc
import contextlib
import itertools
import json
import logging
import os
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import joblib
import numpy as np

from .config import ModelConfig, TeleopConfig
from .progress import progress_bar
from .records import RunRecord, configs_json, record_path
from .runner import run_case

logger = logging.getLogger(__name__)

PARENT_POLL_SECONDS = 0.5
"""How often a local worker checks that the sweep's process is still alive."""


class StoredRun(abc.ABC):
    """A run kind of the result store: where its record lives, the configs that made it, how to run it.

    The record of a run lives at ``out/<case>/<label>_seed<k>.json`` (its :meth:`key`). By default a
    record is a JSON mapping holding at least ``case``, ``model``, ``seed`` and the ``config`` and
    ``model_config`` of :meth:`configs`; a run kind with a typed record overrides :meth:`read_record`,
    :meth:`write_record` and :meth:`record_configs` (as :class:`Run` does with
    :class:`~.records.RunRecord`).
    """

    @abc.abstractmethod
    def key(self) -> tuple[str, str, int]:
        """``(case, model label, seed)``."""

    @abc.abstractmethod
    def configs(self) -> dict:
        """``{"config": ..., "model_config": ...}`` as stored in this run's record (JSON types)."""

    @abc.abstractmethod
    def execute(self):
        """Run it; its record."""

    @staticmethod
    def read_record(path: Path):
        """The record stored at ``path``. :raises ValueError: naming the file, for a damaged one."""
        try:
            record = json.loads(Path(path).read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise ValueError(f"{path}: not a readable JSON record ({err})") from None
        missing = [key for key in ("case", "model", "seed", "config", "model_config") if key not in record]
        if not isinstance(record, dict) or missing:
            raise ValueError(f"{path}: not a run record (lacks {missing or 'a mapping'})")
        return record

    @staticmethod
    def write_record(record, path: Path) -> None:
        """Write ``record`` at ``path`` atomically (an interrupted write leaves no partial file)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".partial")
        partial.write_text(json.dumps(record, indent=2))
        partial.replace(path)

    @staticmethod
    def record_configs(record) -> dict:
        """The ``config`` and ``model_config`` a stored record was made with."""
        return {key: record.get(key) for key in ("config", "model_config")}

    @staticmethod
    def record_key(record) -> tuple[str, str, int]:
        """``(case, model label, seed)`` of a stored record."""
        return record["case"], record["model"], record["seed"]

    def path(self, out: Path) -> Path:
        """Where this run's record lives."""
        return Path(out) / record_path(*self.key())

    def stored_record(self, out: Path):
        """This run's record in ``out`` if it was made with this run's configs, else None.

        A damaged record is named in a warning and moved aside to ``<name>.damaged``.
        """
        path = self.path(out)
        if not path.exists():
            return None
        try:
            record = self.read_record(path)
        except ValueError as err:
            aside = path.with_name(path.name + ".damaged")
            path.replace(aside)
            logger.warning("damaged run record: %s; moved to %s and run again", err, aside.name)
            return None
        if self.record_configs(record) != self.configs():
            logger.info("%s was stored with another config: running it again", path)
            return None
        return record


@dataclass(frozen=True)
class Run(StoredRun):
    """One (case, model, seed) triple of a reproduction; its record is a :class:`~.records.RunRecord`."""

    case: TeleopConfig
    model: ModelConfig
    seed: int

    def key(self) -> tuple[str, str, int]:
        return self.case.name, self.model.name, self.seed

    def configs(self) -> dict:
        return configs_json(self.case, self.model)

    def execute(self) -> RunRecord:
        return execute(self)

    read_record = staticmethod(RunRecord.read)

    @staticmethod
    def write_record(record: RunRecord, path: Path) -> None:
        record.write(path)

    @staticmethod
    def record_configs(record: RunRecord) -> dict:
        return record.configs()

    @staticmethod
    def record_key(record: RunRecord) -> tuple[str, str, int]:
        return record.case, record.model, record.seed


def load_records(out: Path, kind: type[StoredRun] = Run) -> list:
    """Every record of run kind ``kind`` stored in the result store ``out``
    (``<case>/<model>_seed<k>.json``), sorted by (case, model, seed); a damaged record is named in a
    warning and skipped.

    :raises ValueError: when ``out`` is not a directory or holds no valid record.
    """
    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"result store {str(out)!r} is not a directory")
    records = []
    for path in sorted(out.glob("*/*.json")):
        try:
            records.append(kind.read_record(path))
        except ValueError as err:
            logger.warning("damaged run record: %s; skipped", err)
    if not records:
        raise ValueError(f"result store {str(out)!r} holds no record (<case>/<model>_seed<k>.json)")
    return sorted(records, key=kind.record_key)


def check_distinct(runs: Sequence[StoredRun]) -> None:
    """Refuse runs that would share a record: two configs (or model labels) with the same name.

    :raises ValueError: naming the shared case, model and seed.
    """
    seen = set()
    for run in runs:
        key = run.path(Path())
        if key in seen:
            case, label, seed = run.key()
            raise ValueError(
                f"two runs of case {case!r}, model {label!r}, seed {seed} would share "
                f"the record {key}: give each case config its own name (and each model its own label)"
            )
        seen.add(key)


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


def execute(run: Run) -> RunRecord:
    """Run one triple; its record."""
    return RunRecord.from_result(run.case, run.model, run.seed, run_case(run.case, run.seed, run.model))


def execute_all(
    runs: Sequence[StoredRun],
    out: Path,
    *,
    n_jobs: int = 1,
    force: bool = False,
    scheduler: str | None = None,
    progress: bool = False,
) -> list:
    """Run what is not stored yet with its current config (everything with ``force``); all records.

    :param n_jobs: local processes (joblib); ignored with ``scheduler``.
    :param scheduler: address of a Dask distributed scheduler (``"tcp://host:8786"``) to run on its
        workers instead (needs the ``dask`` extra: ``pip install "solar_gp[dask]"``).
    :param progress: show progress on stderr (a tqdm bar on a terminal, a line every few seconds
        otherwise; see :mod:`solar_gp.experiment.progress`).
    :raises ValueError: before anything runs, when two runs would share a record (:func:`check_distinct`).
    """
    check_distinct(runs)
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
        with progress_bar(total=len(todo), desc="sweep", unit="run", enabled=progress and bool(todo)) as bar:
            for i, record in results:
                _store(todo[i], record, out)
                records[todo[i].path(out)] = record
                bar.update()
    return [records[run.path(out)] for run in runs]


def _indexed(index: int, run: StoredRun) -> tuple[int, Any]:
    """``(index, run.execute())``: results arrive out of order."""
    return index, run.execute()


def _store(run: StoredRun, record, out: Path) -> None:
    """Write ``record`` as the run's file, atomically (an interrupted write leaves no partial file)."""
    run.write_record(record, run.path(out))
    logger.info("%s / %s / seed %d: stored", *run.key())


def _exit_with_parent(parent_pid: int) -> None:
    """Initializer of a local worker: exit as soon as the sweep's process (``parent_pid``) is gone.

    A sweep killed by SIGKILL cannot shut its workers down; without this they would finish their run
    and idle for minutes.
    """

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


@contextlib.contextmanager
def _backend(scheduler: str | None) -> Iterator[None]:
    """Local joblib processes that exit with this one, or joblib's Dask backend on ``scheduler``'s cluster."""
    if scheduler is None:
        with joblib.parallel_config(backend="loky", initializer=_exit_with_parent, initargs=(os.getpid(),)):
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


def summarize(records: list[RunRecord]) -> dict:
    """Mean and spread over seeds of each (case, model): {(case, model): {metric: (mean, std)}}, over
    each record's :meth:`~.records.RunRecord.metrics`.

    A metric is summarised where every record of the group has it (records stored by an older
    version of the package may lack newer ones).
    """
    grouped: dict[tuple[str, str], list[dict]] = {}
    for record in records:
        grouped.setdefault((record.case, record.model), []).append(record.metrics())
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
