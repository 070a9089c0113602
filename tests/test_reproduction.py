"""Slow reproduction runs of the paper's experiments: ``python -m pytest -m slow`` (about 10 minutes).

Table I: every case over its three seeds must reach the paper's RMSE or better in the frozen pass, and
the frozen pass must be no worse than the last training pass (the published code's frozen pass was
3-5 times worse, its optimiser never moving).
"""

from pathlib import Path

import numpy as np
import pytest

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, run_case
from solar_gp.experiment.sine import GrowingSineConfig, run_growing_sine

pytestmark = pytest.mark.slow

CONFIGS = sorted((Path(__file__).resolve().parent.parent / "configs" / "table1").glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_table1_case_meets_the_paper(path):
    case = load_config(TeleopConfig, path)
    summaries = [run_case(case, seed).summary() for seed in case.seeds]
    frozen = np.mean([s["frozen_rmse"] for s in summaries])
    last_training = np.mean([s["last_train_pass_rmse"] for s in summaries])
    assert frozen <= case.paper.rmse, summaries
    assert frozen <= last_training, summaries
    assert all(s["num_failed_updates"] == 0 for s in summaries)


def test_fig3_growing_sine_opens_local_models():
    result = run_growing_sine(GrowingSineConfig())
    assert result.solar.num_models >= 4
    assert result.total_inducing == result.sgpr.Z.shape[0]
    assert all(np.isfinite(value) for value in result.rmse.values())
