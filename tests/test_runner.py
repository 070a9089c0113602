"""solar_gp.experiment.runner: every shipped config runs end to end, shrunk; the default job."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import (
    LoopConfig,
    ModelConfig,
    TeleopConfig,
    build_model,
    build_robot,
    build_waypoints,
    run_case,
    shrunk,
)

CONFIGS = sorted((Path(__file__).resolve().parent.parent / "configs" / "table1").glob("*.yaml"))
LARGER = sorted((Path(__file__).resolve().parent.parent / "configs").glob("larger_*.yaml"))


def test_every_table1_case_is_shipped():
    assert {path.stem for path in CONFIGS} == {"pentagon", "spiral", "star", "helix", "circle", "triangle"}


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_shipped_case_starts_at_the_start_pose_and_stays_in_reach(path):
    case = load_config(TeleopConfig, path)
    robot = build_robot(case.robot)
    start = robot.fk(np.asarray(case.q0)[None, :])[0]
    waypoints = build_waypoints(case.trajectory, start)
    np.testing.assert_allclose(waypoints[0], start, atol=1e-9)
    assert np.linalg.norm(waypoints, axis=1).max() < 0.95 * robot.reach
    assert case.paper.rmse is not None and len(case.seeds) == 3


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_shipped_case_runs_shrunk_and_tracks(path):
    case = shrunk(load_config(TeleopConfig, path), num_points=25, max_iters=25, num_train_passes=2)
    result = run_case(case, seed=0)
    summary = result.summary()
    assert result.pass_rmse.shape == (3,)
    assert summary["frozen_rmse"] < 0.01, summary
    assert summary["frozen_rmse"] <= summary["first_pass_rmse"]


def test_larger_paths_start_at_the_start_pose_and_stay_in_reach_of_their_table1_arm():
    assert {path.stem for path in LARGER} == {"larger_pentagon", "larger_star", "larger_helix"}
    for path in LARGER:
        case = load_config(TeleopConfig, path)
        table1 = load_config(
            TeleopConfig, path.parent / "table1" / f"{path.stem.removeprefix('larger_')}.yaml"
        )
        assert (case.robot, case.q0, case.model, case.loop) == (
            table1.robot,
            table1.q0,
            table1.model,
            table1.loop,
        )
        robot = build_robot(case.robot)
        start = robot.fk(np.asarray(case.q0)[None, :])[0]
        waypoints = build_waypoints(case.trajectory, start)
        np.testing.assert_allclose(waypoints[0], start, atol=1e-9)
        assert np.linalg.norm(waypoints, axis=1).max() < 0.95 * robot.reach
        assert (
            np.ptp(waypoints, axis=0).max()
            > 1.4 * np.ptp(build_waypoints(table1.trajectory, start), axis=0).max()
        )


def test_build_model_errors():
    with pytest.raises(ValueError, match="unknown model kind 'gpflow'"):
        build_model(ModelConfig("gpflow", {}), seed=0)
    with pytest.raises(ValueError, match="model 'solar'"):
        build_model(ModelConfig("solar", {"num_inducers": 3}), seed=0)
    with pytest.raises(ValueError, match="w_gen"):
        build_model(ModelConfig("solar", {"w_gen": 2.0}), seed=0)


def test_q0_and_offset_must_fit_the_robot():
    with pytest.raises(ValueError, match="q0 must have 3 entries"):
        run_case(TeleopConfig(q0=(0.1, 0.2)), seed=0)
    case = TeleopConfig()
    with pytest.raises(ValueError, match="centre_offset must have 2 entries"):
        build_waypoints(replace(case.trajectory, centre_offset=(0.0, 0.0, 0.0)), np.zeros(2))


def test_sensor_noise_must_be_finite_and_non_negative():
    assert LoopConfig(position_noise=0.001, joint_noise_degrees=0.5).position_noise == 0.001
    for name, value in (
        ("position_noise", -0.1),
        ("position_noise", float("nan")),
        ("joint_noise_degrees", float("inf")),
    ):
        with pytest.raises(ValueError, match=f"loop.{name}"):
            LoopConfig(**{name: value})


def test_built_in_default_job_is_the_pentagon_case():
    pentagon = load_config(TeleopConfig, next(path for path in CONFIGS if path.stem == "pentagon"))
    default = TeleopConfig()
    for field_name in ("robot", "q0", "trajectory", "model", "loop", "seeds"):
        assert getattr(default, field_name) == getattr(pentagon, field_name), field_name


FIG5 = Path(__file__).resolve().parent.parent / "configs" / "fig5_baxter.yaml"


def test_fig5_case_starts_at_the_neutral_hand_and_runs_in_parallel():
    case = load_config(TeleopConfig, FIG5)
    robot = build_robot(case.robot)
    start = robot.fk(np.asarray(case.q0)[None, :])[0]
    np.testing.assert_allclose(build_waypoints(case.trajectory, start)[0], start, atol=1e-4)
    assert case.loop.rate_hz == 50.0
    small = shrunk(case, num_points=40, max_iters=10, num_train_passes=2)
    result = run_case(replace(small, loop=replace(small.loop, rate_hz=100.0)), seed=0)
    summary = result.summary()
    assert summary["num_updates"] >= 1 and result.pass_rmse.shape == (3,)
    assert summary["frozen_rmse"] < summary["first_pass_rmse"] and summary["frozen_rmse"] < 0.02, summary
    with pytest.raises(ValueError, match="use_snapshot must be true with loop.rate_hz"):
        run_case(replace(small, loop=replace(small.loop, use_snapshot=False)), seed=0)
