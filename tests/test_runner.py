"""solar_gp.experiment.runner and .outputs: every shipped config runs end to end, shrunk; the default job;
the outputs of ``run --out``."""

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from solar_gp import SolarGP, cli
from solar_gp.experiment.config import load_config, to_mapping
from solar_gp.experiment.outputs import METRICS, SeedRun, prepare_directory, write_run_outputs
from solar_gp.experiment.runner import (
    LoopConfig,
    ModelConfig,
    TeleopConfig,
    build_model,
    build_robot,
    build_waypoints,
    run_case,
    shrunk,
    train_case,
)
from solar_gp.teleop.loop import Checkpoint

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
    with pytest.raises(ValueError, match="center_offset must have 2 entries"):
        build_waypoints(replace(case.trajectory, center_offset=(0.0, 0.0, 0.0)), np.zeros(2))


def test_sensor_noise_must_be_finite_and_non_negative():
    assert LoopConfig(position_noise=0.001, joint_noise_degrees=0.5).position_noise == 0.001
    for name, value in (
        ("position_noise", -0.1),
        ("position_noise", float("nan")),
        ("joint_noise_degrees", float("inf")),
    ):
        with pytest.raises(ValueError, match=f"loop.{name}"):
            LoopConfig(**{name: value})


def test_update_budget_and_restarts_are_checked():
    loop = LoopConfig(rate_hz=50.0, max_batch=20, update_budget=0.5, max_restarts=2)
    assert (loop.max_batch, loop.update_budget, loop.max_restarts) == (20, 0.5, 2)
    for name, value in (("max_batch", 0), ("max_restarts", -1), ("update_budget", 0.0), ("max_batch", True)):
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


# ------------------------------------------------------------------------------ run outputs (run --out)


@pytest.fixture(scope="module")
def trained_tiny():
    case = shrunk(TeleopConfig(), num_points=12, max_iters=10, num_train_passes=1)
    return case, train_case(case, seed=0)


def test_run_outputs_hold_config_metrics_traces_model_and_plots(trained_tiny, tmp_path):
    case, (result, model) = trained_tiny
    out = prepare_directory(tmp_path / "run")
    written = write_run_outputs(out, case, [SeedRun(0, result, model)])
    names = ["config.yaml", "metrics.json", "trace_seed0.csv", "model_seed0.npz", "paths.png", "timeline.png"]
    assert sorted(path.name for path in out.iterdir()) == sorted(names)
    assert sorted(written) == sorted(out.iterdir())
    assert load_config(TeleopConfig, out / "config.yaml") == replace(case, seeds=(0,))

    metrics = json.loads((out / "metrics.json").read_text())
    assert (metrics["case"], metrics["model"]) == (case.name, case.model.name)
    (entry,) = metrics["seeds"]
    assert entry["seed"] == 0 and entry["rmse_per_pass"] == result.pass_rmse.tolist()
    summary = result.summary()
    assert {name: entry[name] for name in METRICS} == {name: summary[name] for name in METRICS}

    with (out / "trace_seed0.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == result.errors.size
    np.testing.assert_array_equal([float(row["error"]) for row in rows], result.errors)
    np.testing.assert_array_equal(
        [[float(row["target_x"]), float(row["target_y"])] for row in rows], result.targets
    )
    np.testing.assert_array_equal(
        [[float(row["reached_x"]), float(row["reached_y"])] for row in rows], result.reached
    )
    assert [int(row["pass"]) for row in rows] == result.pass_index.tolist()
    assert [int(row["models"]) for row in rows] == result.num_models.tolist()
    assert [i for i, row in enumerate(rows) if row["update"] == "1"] == result.update_steps.tolist()

    loaded = SolarGP.load(out / entry["model_file"])
    X = result.reached[:5]
    for got, want in zip(loaded.predict(X), model.predict(X)):
        np.testing.assert_array_equal(got, want)


def test_run_out_refuses_a_non_empty_directory_without_force(trained_tiny, tmp_path, monkeypatch, capsys):
    case, trained = trained_tiny
    monkeypatch.setattr(cli, "train_case", lambda config, seed, **options: trained)
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "trace_seed5.csv").write_text("stale")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["run", "--out", str(out)])
    assert exit_info.value.code == 2
    assert f"output directory {str(out)!r} is not empty" in capsys.readouterr().err
    assert sorted(path.name for path in out.iterdir()) == ["notes.txt", "trace_seed5.csv"], "nothing written"
    assert cli.main(["run", "--out", str(out), "--force"]) == 0
    assert f"files to {out}" in capsys.readouterr().out
    assert (out / "notes.txt").read_text() == "mine" and not (out / "trace_seed5.csv").exists()
    assert (out / "model_seed0.npz").exists() and (out / "timeline.png").exists()
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="is a file"):
        prepare_directory(tmp_path / "file")


def test_run_outputs_of_a_model_without_a_file_format(tmp_path, caplog):
    case = shrunk(
        replace(TeleopConfig(), model=ModelConfig("streaming_sgp", {"num_inducing": 8, "max_iters": 5})),
        num_points=10,
        num_train_passes=1,
    )
    result, model = train_case(case, seed=0)
    written = write_run_outputs(prepare_directory(tmp_path), case, [SeedRun(0, result, model)])
    assert "model_seed0.npz" not in {path.name for path in written}
    assert json.loads((tmp_path / "metrics.json").read_text())["seeds"][0]["model_file"] is None
    assert "cannot be saved" in caplog.text


# ------------------------------------------------------------------------------ checkpoints and resuming


def resumable_case():
    """A short sequential case that opens several local models (w_gen 0.999, a model for any pair)."""
    case = shrunk(TeleopConfig(), num_points=20, max_iters=10, num_train_passes=2)
    params = {**case.model.params, "w_gen": 0.999, "min_new_pairs": 1}
    return replace(case, model=replace(case.model, params=params))


def test_a_run_resumed_from_each_checkpoint_equals_the_uninterrupted_run(tmp_path):
    case = resumable_case()
    states = []
    checkpoint = Checkpoint(7, lambda state, model: states.append((state, round_trip(model))))
    whole, model = train_case(case, 0, checkpoint=checkpoint)
    steps = [state.step for state, _ in states]
    assert steps == [10, 20, 30, 40], "a checkpoint waits for the update that learns every pair so far"
    X = whole.reached[:6]
    for state, saved in states:
        resumed, trained = train_case(case, 0, resume=(state, saved))
        np.testing.assert_array_equal(resumed.errors, whole.errors)
        np.testing.assert_array_equal(resumed.joint_commands, whole.joint_commands)
        np.testing.assert_array_equal(resumed.update_steps, whole.update_steps)
        np.testing.assert_array_equal(resumed.new_model_steps, whole.new_model_steps)
        assert trained.num_models == model.num_models > 1
        for got, want in zip(trained.predict(X), model.predict(X)):
            np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match="at step 41, outside the 40 training steps"):
        train_case(case, 0, resume=(replace(states[0][0], step=41), states[0][1]))


def round_trip(model):
    buffer = io.BytesIO()
    model.save(buffer)
    buffer.seek(0)
    return type(model).load(buffer)


def test_checkpointing_needs_one_seed_an_out_dir_and_a_model_with_a_file(tmp_path, capsys):
    config = tmp_path / "case.yaml"
    config.write_text(yaml.safe_dump({"model": {"kind": "exact_gp", "params": {}}}))
    for argv, message in [
        (["--checkpoint-every", "5"], "needs --out DIR"),
        (["--checkpoint-every", "5", "--out", str(tmp_path / "a"), "--seeds", "0", "1"], "runs one seed"),
        (
            ["--config", str(config), "--checkpoint-every", "5", "--out", str(tmp_path / "b")],
            "no file format",
        ),
        (["--resume", str(tmp_path / "c"), "--seeds", "0"], "takes the config, seed"),
        (["--resume", str(tmp_path)], "holds no checkpoint"),
    ]:
        with pytest.raises(SystemExit):
            cli.main(["run", *argv])
        assert message in capsys.readouterr().err, argv


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SIGKILL")
def test_a_run_killed_and_resumed_ends_as_an_uninterrupted_run(tmp_path):
    case = replace(resumable_case(), name="resumable", seeds=(0,))
    config = tmp_path / "case.yaml"
    config.write_text(yaml.safe_dump(json.loads(json.dumps(to_mapping(case)))))
    env = {**os.environ, "PYTHONPATH": str(Path(cli.__file__).parents[1])}
    solar_gp = [sys.executable, "-m", "solar_gp.cli", "run"]

    def run(*argv, **kwargs):
        return subprocess.run(
            [*solar_gp, *argv], env=env, capture_output=True, text=True, timeout=300, **kwargs
        )

    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert run("--config", str(config), "--out", str(whole), "--checkpoint-every", "10").returncode == 0
    assert not (whole / "checkpoint").exists(), "a finished run removes its checkpoint"
    child = subprocess.Popen(
        [*solar_gp, "--config", str(config), "--out", str(killed), "--checkpoint-every", "10"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 240
    while not (killed / "checkpoint" / "checkpoint.json").exists():
        assert child.poll() is None and time.monotonic() < deadline, "no checkpoint before the run ended"
        time.sleep(0.01)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert not (killed / "metrics.json").exists(), "the run was killed before it finished"
    resumed = run("--resume", str(killed))
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming case 'resumable', seed 0, from step" in resumed.stdout
    assert (killed / "trace_seed0.csv").read_text() == (whole / "trace_seed0.csv").read_text()
    a, b = (SolarGP.load(path / "model_seed0.npz") for path in (whole, killed))
    assert a.num_models == b.num_models
    X = np.random.default_rng(0).uniform(0.2, 0.6, size=(5, 2))
    for got, want in zip(b.predict(X), a.predict(X)):
        np.testing.assert_array_equal(got, want)
