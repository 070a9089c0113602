"""Slow reproduction runs of the paper's experiments: ``python -m pytest -m slow`` (about 3 minutes).

Table I targets, each case over its three seeds: the frozen pass at or below the paper's RMSE, no
worse than the last training pass (the published code's frozen pass was 3-5 times worse, its
optimiser never moving), and better than one streaming sparse GP of the same inducing count.
"""

import functools
from pathlib import Path

import numpy as np
import pytest

from solar_gp.experiment.config import ModelConfig, TeleopConfig, case_files, load_config
from solar_gp.experiment.runner import run_case
from solar_gp.experiment.sine import GrowingSineConfig, run_growing_sine

pytestmark = pytest.mark.slow

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs" / "table1"
CASES = tuple(case_files(CONFIG_DIR))


@functools.cache
def summaries(name, model="solar"):
    """Loop summaries of one Table I case over its seeds, for SolarGP (the case's model) or the
    streaming sparse GP of the same inducing count (each run once per test session)."""
    case = load_config(TeleopConfig, CONFIG_DIR / f"{name}.yaml")
    if model == "solar":
        config = case.model
    else:
        config = ModelConfig("streaming_sgp", {"num_inducing": case.model.params["num_inducing"]})
    return case, [run_case(case, seed, config).summary() for seed in case.seeds]


def mean_of(runs, metric):
    return np.mean([s[metric] for s in runs])


@pytest.mark.parametrize("name", CASES)
def test_table1_frozen_pass_meets_the_paper(name):
    case, runs = summaries(name)
    assert mean_of(runs, "frozen_rmse") <= case.paper.rmse, runs
    assert all(s["num_failed_updates"] == 0 for s in runs)


@pytest.mark.parametrize("name", CASES)
def test_table1_frozen_pass_no_worse_than_training(name):
    _, runs = summaries(name)
    assert mean_of(runs, "frozen_rmse") <= mean_of(runs, "last_train_pass_rmse"), runs


@pytest.mark.parametrize("name", CASES)
def test_table1_ahead_of_one_streaming_sparse_gp(name):
    _, solar = summaries(name)
    _, streaming = summaries(name, "streaming_sgp")
    assert mean_of(solar, "frozen_rmse") < mean_of(streaming, "frozen_rmse"), (solar, streaming)


def test_fig3_growing_sine_opens_local_models():
    result = run_growing_sine(GrowingSineConfig())
    assert result.solar.num_models >= 4
    assert result.total_inducing == result.sgpr.Z.shape[0]
    assert all(np.isfinite(value) for value in result.rmse.values())
