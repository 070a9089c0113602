"""solar_gp.experiment.sweep and .records: the resumable store, its typed records, damaged records,
grids of settings, runs on a Dask cluster, and a killed sweep."""

import json
import logging
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import distributed
import numpy as np
import pytest
import yaml

import solar_gp.experiment.sweep as sweep
from solar_gp.experiment.config import to_mapping
from solar_gp.experiment.records import SCHEMA_VERSION, RunRecord
from solar_gp.experiment.runner import ModelConfig, TeleopConfig, run_case, shrunk
from solar_gp.experiment.sweep import execute_all, grid_runs, load_records, runs_of, summarize


def tiny_case(**changes):
    return replace(shrunk(TeleopConfig(), num_points=12, max_iters=10, num_train_passes=1), **changes)


def fake_record(case, model, seed, summary):
    """A record with the given identity and summary, and one step of trace."""
    return RunRecord(
        case=case,
        model=model,
        seed=seed,
        summary=summary,
        pass_rmse=(0.01,),
        errors=(0.01,),
        update_steps=(),
        update_seconds=(),
        new_model_steps=(),
        last_pass_targets=((0.0, 0.0),),
        last_pass_reached=((0.0, 0.01),),
        inducing_inputs=(),
        config=TeleopConfig(name=case),
        model_config=ModelConfig(label=model),
    )


def test_sweep_stores_resumes_and_summarizes(tmp_path, monkeypatch):
    case = tiny_case(seeds=(0, 1), baselines=(ModelConfig("exact_gp", {"max_iters": 10}, label="exact"),))
    runs = runs_of([case])
    assert [(r.model.name, r.seed) for r in runs] == [("solar", 0), ("solar", 1), ("exact", 0), ("exact", 1)]
    records = execute_all(runs, tmp_path)
    assert all(run.path(tmp_path).exists() for run in runs)
    assert not list(tmp_path.rglob("*.partial")), "records are written atomically"
    table = summarize(records)
    assert table[("pentagon", "exact")]["seeds"] == (2, 0.0)
    mean, std = table[("pentagon", "solar")]["frozen_rmse"]
    assert mean == pytest.approx(np.mean([r.summary["frozen_rmse"] for r in records[:2]]))

    real_run_case = sweep.run_case
    monkeypatch.setattr(sweep, "run_case", lambda *a, **k: pytest.fail("a stored run was run again"))
    again = execute_all(runs, tmp_path)
    assert again == records

    changed = replace(case, model=replace(case.model, params={**case.model.params, "max_iters": 5}))
    rerun = []
    monkeypatch.setattr(sweep, "run_case", lambda *a, **k: rerun.append(a[1]) or real_run_case(*a, **k))
    records = execute_all(runs_of([changed], with_baselines=False), tmp_path)
    assert rerun == [0, 1], "a run stored with another config must be run again"
    assert all(r.model_config.params["max_iters"] == 5 for r in records)


def test_grid_runs_cover_every_combination_and_seed():
    case = tiny_case(seeds=(0, 1, 2))
    runs = grid_runs([case], {"w_gen": [0.5, 0.9], "weighting": ["nearest", "precision"]}, seeds=[3, 4])
    assert len(runs) == 2 * 2 * 2 and {run.seed for run in runs} == {3, 4}
    labels = {run.model.name for run in runs}
    assert "solar[w_gen=0.5,weighting=nearest]" in labels and len(labels) == 4
    run = next(r for r in runs if r.model.name == "solar[w_gen=0.9,weighting=precision]")
    assert run.model.params == {**case.model.params, "w_gen": 0.9, "weighting": "precision"}
    assert [r.model.name for r in grid_runs([case], {})] == ["solar"] * 3
    for bad in ({"w_gen": []}, {"w_gen": 0.5}, {"weighting": "nearest"}):
        with pytest.raises(ValueError, match="must be a non-empty list"):
            grid_runs([case], bad)


def test_runs_on_a_dask_cluster_are_stored_by_the_caller(tmp_path):
    runs = grid_runs([tiny_case(seeds=(0,))], {"w_gen": [0.5, 0.9]})
    local = execute_all(runs, tmp_path / "local")
    # One thread per worker, as the README asks: BLAS limits are process-wide (runs sharing a process
    # may train on a multi-threaded BLAS and round differently from the local runs).
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        on_dask = execute_all(runs, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert all(run.path(tmp_path / "dask").exists() for run in runs)
    for a, b in zip(local, on_dask):
        assert (a.case, a.model, a.seed) == (b.case, b.model, b.seed)
        assert a.summary["num_updates"] == b.summary["num_updates"]
        np.testing.assert_allclose(a.pass_rmse, b.pass_rmse, rtol=1e-6)


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler at 'tcp://127.0.0.1:1'"):
        execute_all(grid_runs([tiny_case(seeds=(0,))], {}), tmp_path, scheduler="tcp://127.0.0.1:1")


def test_summary_keeps_only_the_metrics_every_record_has():
    old = fake_record("c", "m", 0, {"frozen_rmse": 1.0})
    new = fake_record("c", "m", 1, {"frozen_rmse": 3.0, "last_train_pass_update_seconds": 0.1})
    table = summarize([old, new])
    assert table[("c", "m")]["frozen_rmse"] == (2.0, 1.0)
    assert "last_train_pass_update_seconds" not in table[("c", "m")]


@pytest.fixture(scope="module")
def one_result():
    """One real run of the tiny case, which every faked run below returns."""
    case = tiny_case(seeds=(0,))
    return case, run_case(case, 0)


def faked(monkeypatch, one_result, seeds=(0, 1)):
    """The tiny case's runs over ``seeds``, with ``run_case`` returning ``one_result``; the seeds it ran."""
    case, result = one_result
    ran = []
    monkeypatch.setattr(sweep, "run_case", lambda config, seed, model: ran.append(seed) or result)
    return runs_of([replace(case, seeds=seeds)]), ran


def test_a_record_round_trips_through_its_json(one_result, tmp_path):
    case, result = one_result
    record = RunRecord.from_result(case, case.model, 0, result)
    record.write(tmp_path / record.relative_path)
    assert RunRecord.read(tmp_path / record.relative_path) == record
    assert record.schema_version == SCHEMA_VERSION and record.is_own_model
    assert record.pass_rmse == tuple(result.pass_rmse) and len(record.errors) == result.errors.size


def without(key):
    return lambda text: json.dumps({k: v for k, v in json.loads(text).items() if k != key})


DAMAGES = {
    "truncated": lambda text: text[: len(text) // 2],
    "empty": lambda text: "",
    "a JSON list": lambda text: "[1, 2, 3]",
    "a stray JSON document": lambda text: json.dumps({"note": "not a record"}),
    "missing summary": without("summary"),
    "unversioned": without("schema_version"),
    "wrong type": lambda text: json.dumps({**json.loads(text), "seed": "zero"}),
    "another run's record": lambda text: json.dumps({**json.loads(text), "seed": 7}),
}
MESSAGES = {
    "truncated": "not valid JSON",
    "empty": "not valid JSON",
    "a JSON list": "a run record is a JSON object, got a JSON list",
    "a stray JSON document": "schema version None",
    "missing summary": r"missing \['summary'\]",
    "unversioned": "schema version None",
    "wrong type": "record.seed must be of type int",
    "another run's record": "belongs at pentagon/solar_seed7.json",
}


@pytest.mark.parametrize("damage", list(DAMAGES), ids=list(DAMAGES))
def test_a_damaged_record_is_named_moved_aside_and_run_again(
    monkeypatch, one_result, tmp_path, caplog, damage
):
    runs, ran = faked(monkeypatch, one_result)
    execute_all(runs, tmp_path)
    path = runs[0].path(tmp_path)
    damaged = DAMAGES[damage](path.read_text())
    path.write_text(damaged)
    ran.clear()
    with caplog.at_level(logging.WARNING, logger="solar_gp.experiment.sweep"):
        records = execute_all(runs, tmp_path)
    assert ran == [0], "the damaged run, and only it, runs again"
    assert str(path) in caplog.text and "damaged run record" in caplog.text
    assert re.search(MESSAGES[damage], caplog.text)
    assert path.with_name(path.name + ".damaged").read_text() == damaged
    assert RunRecord.read(path) == records[0]


def test_plot_skips_damaged_records_and_stray_files_with_a_warning(monkeypatch, one_result, tmp_path, caplog):
    runs, _ = faked(monkeypatch, one_result)
    execute_all(runs, tmp_path)
    runs[1].path(tmp_path).write_text("{")
    stray = tmp_path / "pentagon" / "notes.json"
    stray.write_text("[]")
    with caplog.at_level(logging.WARNING, logger="solar_gp.experiment.sweep"):
        records = load_records(tmp_path)
    assert [(r.case, r.seed) for r in records] == [("pentagon", 0)]
    assert str(runs[1].path(tmp_path)) in caplog.text and str(stray) in caplog.text
    assert caplog.text.count("damaged run record") == 2 and "skipped" in caplog.text
    assert runs[1].path(tmp_path).exists(), "reading a store changes nothing in it"
    for path in tmp_path.glob("*/*.json"):
        path.write_text("")
    with pytest.raises(ValueError, match="holds no record"):
        load_records(tmp_path)


def test_two_configs_with_one_name_are_refused_before_anything_runs(monkeypatch, tmp_path):
    monkeypatch.setattr(sweep, "run_case", lambda *a, **k: pytest.fail("nothing may run"))
    case = tiny_case(seeds=(0,))
    other = replace(case, q0=(0.2, 0.9, 0.9))
    with pytest.raises(ValueError, match="case 'pentagon', model 'solar', seed 0 would share the record"):
        execute_all(runs_of([case, other]), tmp_path)
    with pytest.raises(ValueError, match="would share the record"):
        execute_all(grid_runs([case, case], {}), tmp_path)
    assert not list(tmp_path.iterdir())


def session_processes(session: int) -> list[int]:
    """The live processes of a session (Linux /proc)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == session and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the process table in /proc")
def test_a_killed_sweep_leaves_no_worker_behind_and_resumes(tmp_path):
    seeds = tuple(range(12))  # enough runs that the sweep is still running when it is killed
    case = tiny_case(seeds=seeds)
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(json.loads(json.dumps(to_mapping(case)))))
    store = tmp_path / "store"
    argv = [sys.executable, "-m", "solar_gp.cli", "sweep", "--config", str(config), "--out", str(store)]
    env = {**os.environ, "PYTHONPATH": str(Path(sweep.__file__).parents[2])}
    child = subprocess.Popen(
        [*argv, "--jobs", "2"],
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 240
        while not list(store.glob("*/*.json")) or len(session_processes(child.pid)) < 3:
            assert child.poll() is None, child.stderr.read().decode()
            assert time.monotonic() < deadline, "the sweep stored no record in time"
            time.sleep(0.2)
        stored = {path: path.stat().st_mtime_ns for path in store.glob("*/*.json")}
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
        deadline = time.monotonic() + 60
        while session_processes(child.pid):
            assert time.monotonic() < deadline, f"workers left behind: {session_processes(child.pid)}"
            time.sleep(0.2)
    finally:
        for pid in session_processes(child.pid):
            os.kill(pid, signal.SIGKILL)
        child.stderr.close()
    assert len(stored) < len(seeds), "the sweep was killed before it finished"
    resumed = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=240)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(seeds)} runs in {store}" in resumed.stdout
    assert len(list(store.glob("*/*.json"))) == len(seeds)
    assert all(path.stat().st_mtime_ns == mtime for path, mtime in stored.items()), "stored runs are kept"
