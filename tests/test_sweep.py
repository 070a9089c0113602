"""solar_gp.experiment.sweep: the resumable store, grids of settings, and runs on a Dask cluster."""

from dataclasses import replace

import distributed
import numpy as np
import pytest

import solar_gp.experiment.sweep as sweep
from solar_gp.experiment.runner import ModelConfig, TeleopConfig, shrunk
from solar_gp.experiment.sweep import execute_all, grid_runs, runs_of, summarize


def tiny_case(**changes):
    return replace(shrunk(TeleopConfig(), num_points=12, max_iters=10, num_train_passes=1), **changes)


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
    assert mean == pytest.approx(np.mean([r["summary"]["frozen_rmse"] for r in records[:2]]))

    real_run_case = sweep.run_case
    monkeypatch.setattr(sweep, "run_case", lambda *a, **k: pytest.fail("a stored run was run again"))
    again = execute_all(runs, tmp_path)
    assert again == records

    changed = replace(case, model=replace(case.model, params={**case.model.params, "max_iters": 5}))
    rerun = []
    monkeypatch.setattr(sweep, "run_case", lambda *a, **k: rerun.append(a[1]) or real_run_case(*a, **k))
    records = execute_all(runs_of([changed], with_baselines=False), tmp_path)
    assert rerun == [0, 1], "a run stored with another config must be run again"
    assert all(r["model_config"]["params"]["max_iters"] == 5 for r in records)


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
        assert (a["case"], a["model"], a["seed"]) == (b["case"], b["model"], b["seed"])
        assert a["summary"]["num_updates"] == b["summary"]["num_updates"]
        np.testing.assert_allclose(a["pass_rmse"], b["pass_rmse"], rtol=1e-6)


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler at 'tcp://127.0.0.1:1'"):
        execute_all(grid_runs([tiny_case(seeds=(0,))], {}), tmp_path, scheduler="tcp://127.0.0.1:1")


def test_summary_keeps_only_the_metrics_every_record_has():
    old = {"case": "c", "model": "m", "summary": {"frozen_rmse": 1.0}}
    new = {"case": "c", "model": "m", "summary": {"frozen_rmse": 3.0, "last_train_pass_update_seconds": 0.1}}
    table = summarize([old, new])
    assert table[("c", "m")]["frozen_rmse"] == (2.0, 1.0)
    assert "last_train_pass_update_seconds" not in table[("c", "m")]
