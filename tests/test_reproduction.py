"""Slow reproduction runs of the paper's experiments: ``python -m pytest -m slow`` (about 8 minutes).

Table I targets, each case over its three seeds: the frozen pass at or below the paper's RMSE, and no
worse than the last training pass (the published code's frozen pass was 3-5 times worse, its
optimiser never moving).
"""

import functools
from pathlib import Path

import numpy as np
import pytest

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, run_case
from solar_gp.experiment.sine import GrowingSineConfig, run_growing_sine

pytestmark = pytest.mark.slow

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs" / "table1"
CASES = ("pentagon", "spiral", "star", "helix", "circle", "triangle")
NO_WORSE = 1.05
"""Frozen pass at most 5 % above the last training pass: once learning has settled the two RMSEs agree
to about 1-2 % and differ in sign from one process to another (pentagon: frozen 0.24 against 0.24 mm
in one run, 0.239 against 0.236 mm in another), so "no worse" cannot be a strict inequality."""
STAR_FROZEN = pytest.mark.xfail(
    strict=True,
    reason="measured at 44bdd8d: star frozen 0.61 mm against 0.53 mm in the last training pass (issue 4)",
)


@functools.cache
def summaries(name):
    """The loop summaries of one Table I case over its seeds (run once per test session)."""
    case = load_config(TeleopConfig, CONFIG_DIR / f"{name}.yaml")
    return case, [run_case(case, seed).summary() for seed in case.seeds]


@pytest.mark.parametrize("name", CASES)
def test_table1_frozen_pass_meets_the_paper(name):
    case, runs = summaries(name)
    assert np.mean([s["frozen_rmse"] for s in runs]) <= case.paper.rmse, runs
    assert all(s["num_failed_updates"] == 0 for s in runs)


@pytest.mark.parametrize("name", [pytest.param(c, marks=STAR_FROZEN) if c == "star" else c for c in CASES])
def test_table1_frozen_pass_no_worse_than_training(name):
    _, runs = summaries(name)
    frozen = np.mean([s["frozen_rmse"] for s in runs])
    assert frozen <= NO_WORSE * np.mean([s["last_train_pass_rmse"] for s in runs]), runs


def test_fig3_growing_sine_opens_local_models():
    result = run_growing_sine(GrowingSineConfig())
    assert result.solar.num_models >= 4
    assert result.total_inducing == result.sgpr.Z.shape[0]
    assert all(np.isfinite(value) for value in result.rmse.values())
