"""The lag benchmark of solar_gp.experiment.benchmarks at tiny size (not timed; the others are run
through the command line in test_cli.py)."""

import math
from dataclasses import replace
from pathlib import Path

import pytest

from solar_gp.experiment.benchmarks import LagRun, lag_benchmark
from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, shrunk
from solar_gp.teleop import UpdateBudget

ROOT = Path(__file__).resolve().parent.parent


def tiny_fig5() -> TeleopConfig:
    """Fig. 5's case at tiny size: 20 waypoints, one training pass at 100 Hz, 5 iterations."""
    case = shrunk(
        load_config(TeleopConfig, ROOT / "configs" / "fig5_baxter.yaml"), num_points=20, max_iters=5
    )
    return replace(case, loop=replace(case.loop, num_train_passes=1, rate_hz=100.0))


def test_every_budget_slowdown_and_seed_runs_once_in_order():
    seen = []
    budgets = {"capped": UpdateBudget(max_pairs=4), "none": None}
    runs = lag_benchmark(tiny_fig5(), budgets, slowdowns=(1, 3), seeds=(0, 1), progress=seen.append)
    assert runs == seen and all(isinstance(run, LagRun) for run in runs)
    assert [(run.budget, run.slowdown, run.seed) for run in runs] == [
        (name, factor, seed) for name in budgets for factor in (1.0, 3.0) for seed in (0, 1)
    ]
    for run in runs:
        assert math.isfinite(run.frozen_rmse) and run.num_faults == 0 and run.num_updates >= 1
        assert run.num_models >= 1 and run.median_checkpoint_bytes > 0
        assert run.median_iterations == 5  # no time target: the model's own iterations
    assert all(run.most_update_pairs <= 4 for run in runs if run.budget == "capped")
    assert all(run.final_update_pairs >= 1 for run in runs)


def test_a_sequential_case_or_no_budget_is_refused():
    case = tiny_fig5()
    with pytest.raises(ValueError, match="no loop.rate_hz"):
        lag_benchmark(replace(case, loop=replace(case.loop, rate_hz=None)), {"none": None})
    with pytest.raises(ValueError, match="budgets must name at least one"):
        lag_benchmark(case, {})
