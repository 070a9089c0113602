"""solar_gp.teleop.runtime: the trainer process (learning, failures kept, crashes reported) and the
parallel teleoperation loop end to end."""

import os
import signal
import time

import numpy as np
import pytest
from conftest import sine_data

from solar_gp import SolarGP
from solar_gp.baselines import StreamingSparseGP
from solar_gp.robots import PlanarArm
from solar_gp.robots.trajectories import circle
from solar_gp.teleop import Trainer, TrainerError, UpdateBudget, run_parallel_teleop, teleoperate
from solar_gp.teleop.loop import prepare_run
from solar_gp.teleop.runtime import DEFAULT_MIN_BATCH

RUN_OPTIONS = {
    "q0": np.array([0.3, 0.9, 0.9]),
    "num_init": 15,
    "init_jitter_degrees": 3.0,
    "num_train_passes": 2,
    "frozen_pass": True,
    "lowpass_coefficient": None,
    "position_noise": 0.0,
    "joint_noise_degrees": 0.0,
    "rng": 0,
}


class ConstantPredictor:
    def __init__(self, value):
        self.value = value

    def predict(self, X):
        return np.full((len(X), 1), self.value), np.ones((len(X), 1))


class CountingModel:
    """A stand-in regressor that counts the pairs it learns; its first updates fail as told."""

    input_dim, output_dim, num_models, is_initialized = 2, 1, 1, True

    def __init__(self, failures=0, error=np.linalg.LinAlgError):
        self.failures, self.error = failures, error
        self.learned = 0
        self.calls = 0

    def update(self, X, Y):
        self.calls += 1
        if self.calls <= self.failures:
            raise self.error("not positive definite")
        self.learned += len(X)

    def predict(self, X):
        return self.snapshot().predict(X)

    def snapshot(self):
        return ConstantPredictor(float(self.learned))


def small_solar():
    model = SolarGP(6, 0.5, max_iters=10, seed=0)
    model.initialize(*sine_data(20, d=2, seed=0))
    return model


@pytest.mark.parametrize("start_method", [None, "spawn"])
def test_trainer_learns_every_pair_and_hands_the_model_back(start_method):
    model = small_solar()
    X_test = sine_data(7, d=2, seed=9)[0]
    with Trainer(model, min_batch=5, start_method=start_method) as trainer:
        before = trainer.snapshot().predict(X_test)
        np.testing.assert_allclose(before[0], model.predict(X_test)[0], rtol=1e-10, atol=1e-12)
        for seed in (1, 2, 3):
            trainer.submit(*sine_data(5, d=2, seed=seed))
    trained = trainer.model
    assert int(np.sum(trained.pair_counts)) + trained.num_unassigned == 20 + 15
    assert sum(r.num_pairs for r in trainer.reports) == 15 and not any(r.failed for r in trainer.reports)
    np.testing.assert_allclose(
        trainer.snapshot().predict(X_test)[0], trained.predict(X_test)[0], rtol=1e-10, atol=1e-12
    )
    assert int(np.sum(model.pair_counts)) == 20, "the caller's copy is not trained"


def test_a_failed_update_keeps_its_pairs_for_the_next():
    with Trainer(CountingModel(failures=1), min_batch=3, start_method="fork") as trainer:
        trainer.submit(np.zeros((3, 2)), np.zeros((3, 1)))
        while not trainer.reports:
            trainer.snapshot()
        trainer.submit(np.zeros((2, 2)), np.zeros((2, 1)))
    assert trainer.reports[0].failed and "not positive definite" in trainer.reports[0].message
    assert [r.num_pairs for r in trainer.reports[1:]] == [5] and not trainer.reports[1].failed
    assert trainer.model.learned == 5 and trainer.unlearned[0].shape == (0, 2)
    assert trainer.snapshot().value == 5.0


def test_by_default_an_update_waits_for_fifty_pairs():
    assert DEFAULT_MIN_BATCH == 50
    with Trainer(CountingModel(), start_method="fork") as trainer:
        assert trainer.min_batch == DEFAULT_MIN_BATCH
        trainer.submit(np.zeros((49, 2)), np.zeros((49, 1)))
        time.sleep(0.5)  # time enough for an update the trainer should not make
        trainer.snapshot()
        assert trainer.reports == []
        trainer.submit(np.zeros((1, 2)), np.zeros((1, 1)))
        while not trainer.reports:
            trainer.snapshot()
    assert [r.num_pairs for r in trainer.reports] == [50]


def test_pairs_a_failed_last_update_could_not_learn_come_back():
    with Trainer(CountingModel(failures=1), min_batch=10, start_method="fork") as trainer:
        trainer.submit(np.ones((3, 2)), np.full((3, 1), 2.0))
    X, Y = trainer.unlearned
    np.testing.assert_array_equal(X, np.ones((3, 2)))
    np.testing.assert_array_equal(Y, np.full((3, 1), 2.0))
    assert trainer.reports[-1].failed and trainer.model.learned == 0


def test_a_crash_in_the_trainer_is_raised_with_its_traceback():
    trainer = Trainer(CountingModel(failures=1, error=TypeError), min_batch=1, start_method="fork")
    trainer.submit(np.zeros((1, 2)), np.zeros((1, 1)))
    with pytest.raises(TrainerError, match="(?s)trainer process failed.*TypeError: not positive definite"):
        trainer.close(timeout=30)


def test_bad_pairs_are_refused_before_they_reach_the_trainer():
    with Trainer(CountingModel(), start_method="fork") as trainer:
        with pytest.raises(ValueError, match="X must have 2 column"):
            trainer.submit(np.zeros((2, 3)), np.zeros((2, 1)))
        with pytest.raises(ValueError, match="finite"):
            trainer.submit(np.full((1, 2), np.nan), np.zeros((1, 1)))
    assert trainer.model.learned == 0 and trainer.reports == []
    with pytest.raises(ValueError, match="closed"):
        trainer.submit(np.zeros((1, 2)), np.zeros((1, 1)))
    with pytest.raises(TypeError, match="lacks 'update'"):
        Trainer(object())
    with pytest.raises(ValueError, match="min_batch"):
        Trainer(CountingModel(), min_batch=0)


def small_circle_run(model, **extra):
    """A 3-link arm along a 5 cm circle of 25 waypoints: two training passes at 50 Hz and a frozen one."""
    robot = PlanarArm([0.4, 0.35, 0.25])
    q0 = np.array([0.3, 0.9, 0.9])
    waypoints = circle(radius=0.05, center=robot.fk(q0[np.newaxis, :])[0] - [0.05, 0.0], num_points=25)
    options = {"q0": q0, "rate_hz": 50.0, "num_init": 15, "min_batch": 5, "num_train_passes": 2, "rng": 0}
    return run_parallel_teleop(model, robot, waypoints, **options, **extra)


def test_parallel_teleop_learns_while_it_tracks():
    result, model = small_circle_run(SolarGP(10, 0.8, max_iters=10, seed=0))
    summary = result.summary()
    assert result.errors.shape == (75,) and result.num_passes == 3
    assert summary["num_updates"] >= 2 and summary["num_failed_updates"] == 0
    assert int(np.sum(model.pair_counts)) == 15 + 50, "every training pair was learned"
    assert np.all(np.diff(result.update_steps) >= 0) and result.update_steps[-1] <= 49
    assert summary["frozen_rmse"] < summary["first_pass_rmse"] and summary["frozen_rmse"] < 0.005
    assert result.num_models[-1] == model.num_models


def test_parallel_teleop_runs_a_baseline_through_copies_of_the_model():
    result, model = small_circle_run(StreamingSparseGP(10, max_iters=10, seed=0))
    assert isinstance(model, StreamingSparseGP) and result.summary()["num_updates"] >= 1
    assert result.summary()["frozen_rmse"] < result.summary()["first_pass_rmse"]


def test_parallel_teleop_rejects_bad_options():
    robot = PlanarArm([0.5, 0.5])
    waypoints = np.array([[0.5, 0.5], [0.6, 0.5]])
    with pytest.raises(ValueError, match="rate_hz"):
        run_parallel_teleop(SolarGP(5, 0.8), robot, waypoints, q0=[0.3, 0.3], rate_hz=0.0)
    with pytest.raises(ValueError, match="min_batch"):
        run_parallel_teleop(SolarGP(5, 0.8), robot, waypoints, q0=[0.3, 0.3], min_batch=0)
    with pytest.raises(ValueError, match="position_noise"):
        run_parallel_teleop(SolarGP(5, 0.8), robot, waypoints, q0=[0.3, 0.3], position_noise=-1.0)
    with pytest.raises(ValueError, match="joint_noise_degrees"):
        run_parallel_teleop(SolarGP(5, 0.8), robot, waypoints, q0=[0.3, 0.3], joint_noise_degrees=np.nan)
    with pytest.raises(ValueError, match="initialised before its trainer starts"):
        Trainer(SolarGP(5, 0.8))


class KillOnce(SolarGP):
    """A SolarGP whose trainer process kills itself (SIGKILL) in the update after ``kill_file`` appears."""

    kill_file = None

    def update(self, X, Y):
        if self.kill_file is not None and os.path.exists(self.kill_file):
            os.remove(self.kill_file)
            os.kill(os.getpid(), signal.SIGKILL)
        super().update(X, Y)


def test_a_trainer_killed_mid_run_is_restarted_from_its_last_good_model(tmp_path):
    model = KillOnce(10, 0.8, max_iters=10, seed=0)
    model.kill_file = str(tmp_path / "kill")
    (tmp_path / "kill").touch()
    result, trained = small_circle_run(model, max_restarts=1)
    assert len(result.faults) == 1 and result.faults[0].restarted
    assert "exit code -9" in result.faults[0].message and 0 <= result.faults[0].step <= 49
    assert int(np.sum(trained.pair_counts)) == 15 + 50, "every pair learned once, none lost with the child"
    assert result.summary()["frozen_rmse"] < result.summary()["first_pass_rmse"]


def test_a_fault_beyond_the_restarts_allowed_is_raised(tmp_path):
    model = KillOnce(10, 0.8, max_iters=10, seed=0)
    model.kill_file = str(tmp_path / "kill")
    (tmp_path / "kill").touch()
    with pytest.raises(TrainerError, match="exit code -9"):
        small_circle_run(model)


def test_a_trained_model_continues_learning_in_the_parallel_loop():
    first, model = small_circle_run(SolarGP(10, 0.8, max_iters=10, seed=0))
    second, model = small_circle_run(model)
    assert int(np.sum(model.pair_counts)) == 15 + 50 + 50, "no new initial pairs"
    assert second.pass_rmse[0] < first.pass_rmse[0], "it starts from what it learned"


def test_a_slow_trainer_within_a_budget_learns_capped_batches_and_every_pair():
    """The lag scenario at small size, through the one loop: the trainer 4x slower, at most 6 pairs and
    about 20 ms per update. How many updates run depends on the machine's load; whatever their number,
    each learns at most 6 pairs (but the last, at close), within the model's iterations, and every pair
    is learned by the end."""
    robot = PlanarArm([0.4, 0.35, 0.25])
    q0 = np.array([0.3, 0.9, 0.9])
    waypoints = circle(radius=0.05, center=robot.fk(q0[np.newaxis, :])[0] - [0.05, 0.0], num_points=25)
    model = SolarGP(10, 0.8, max_iters=20, seed=0)
    setup = prepare_run(model, robot, waypoints, **RUN_OPTIONS)
    trainer = Trainer(model, min_batch=5, budget=UpdateBudget(max_pairs=6, seconds=0.02), slowdown=4.0)
    result, trained = teleoperate(trainer, setup, period=0.02)

    assert all(r.num_pairs <= 6 for r in trainer.reports[:-1]) and not any(r.failed for r in trainer.reports)
    assert all(1 <= r.iterations <= 20 for r in trainer.reports)
    assert sorted(i for r in trainer.reports for i in r.learned) == list(range(50))
    assert int(np.sum(trained.pair_counts)) == 15 + 50 and trained.max_iters == 20 and not result.faults
    assert result.summary()["frozen_rmse"] < result.summary()["first_pass_rmse"]


def test_trainer_reports_say_which_pairs_each_snapshot_includes():
    with Trainer(
        CountingModel(), min_batch=3, budget=UpdateBudget(max_pairs=2), start_method="fork"
    ) as trainer:
        trainer.submit(np.arange(5.0)[:, None].repeat(2, axis=1), np.zeros((5, 1)))
        while not trainer.reports:
            trainer.snapshot()
        assert trainer.reports[0].learned == (0, 4), "an even sub-sample, the oldest and the newest"
    learned = [i for report in trainer.reports for i in report.learned]
    assert sorted(learned) == [0, 1, 2, 3, 4] and trainer.pending()[0].shape == (0, 2)
    assert trainer.model.learned == 5
