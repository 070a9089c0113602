"""Tests for the sequential teleoperation loop: SOLAR-GP and the baselines end to end, then the loop's
bookkeeping (update schedule, retry after a failed update, snapshots, filter, clipping) on fake models."""

import logging
from dataclasses import replace

import numpy as np
import pytest

from solar_gp import baselines
from solar_gp.encoding import AngleEncoder
from solar_gp.local.solar import SolarGP
from solar_gp.robots import PlanarArm, pentagon
from solar_gp.teleop import TeleopResult, run_teleop

Q0 = np.array([0.3, 0.9, 0.9])
PENTAGON_RADIUS = 0.15


@pytest.fixture(autouse=True)
def seeded():
    """GPy's optimiser may draw from numpy's global generator."""
    np.random.seed(0)


@pytest.fixture
def arm():
    return PlanarArm([0.4, 0.35, 0.25])


def pentagon_path(arm, num_points):
    """A pentagon of circumradius 0.15 m whose first vertex is the end effector at Q0."""
    start = arm.fk(Q0)[0]
    return pentagon(PENTAGON_RADIUS, start - [PENTAGON_RADIUS, 0.0], num_points)


class FakeModel:
    """A streaming regressor that predicts the fixed joint angles ``q`` and records what it is given.

    :param q: [n] the predicted joint angles.
    :param failures: exceptions raised by the update calls of these (0-based) indices.
    :param new_models_at: update calls (0-based) after which ``num_models`` grows by one.
    """

    def __init__(self, q, failures=None, new_models_at=()):
        self.q = np.asarray(q, dtype=float)
        self.encoder = AngleEncoder(self.q.size)
        self.failures = dict(failures or {})
        self.new_models_at = set(new_models_at)
        self.num_models = 1
        self.initial_pairs = None
        self.update_calls = []
        self.learned = []
        self.num_predicts = 0

    def initialize(self, X, Y):
        self.initial_pairs = (np.array(X), np.array(Y))

    def update(self, X, Y):
        call = len(self.update_calls)
        self.update_calls.append(X.shape[0])
        if call in self.failures:
            raise self.failures[call]
        self.learned.append((np.array(X), np.array(Y)))
        if call in self.new_models_at:
            self.num_models += 1

    def predict(self, X):
        self.num_predicts += 1
        mean = np.tile(self.encoder.encode(self.q[None, :]), (X.shape[0], 1))
        return mean, np.ones_like(mean)


class SnapshotModel(FakeModel):
    """A FakeModel with ``snapshot()``: frozen copies predicting the angles of the moment they were taken."""

    def __init__(self, q):
        super().__init__(q)
        self.snapshots = []

    def snapshot(self):
        snapshot = FakeModel(self.q.copy())
        self.snapshots.append(snapshot)
        return snapshot

    def update(self, X, Y):
        super().update(X, Y)
        self.q = self.q + 0.01


def assert_consistent(result: TeleopResult, num_waypoints: int, arm):
    """Shapes, indices and derived figures of a result agree with each other and with the arm."""
    num_steps = result.num_passes * num_waypoints
    assert result.targets.shape == result.reached.shape == (num_steps, arm.workspace_dim)
    assert result.joint_commands.shape == (num_steps, arm.num_joints)
    for per_step in (result.errors, result.pass_index, result.num_models, result.predict_seconds):
        assert per_step.shape == (num_steps,)
    np.testing.assert_array_equal(result.pass_index, np.repeat(np.arange(result.num_passes), num_waypoints))
    np.testing.assert_allclose(result.reached, arm.fk(result.joint_commands))
    np.testing.assert_allclose(result.errors, np.linalg.norm(result.targets - result.reached, axis=1))
    assert result.update_steps.shape == result.update_seconds.shape
    assert np.all(np.diff(result.update_steps) >= 0)
    assert np.all(result.predict_seconds >= 0) and np.all(result.update_seconds >= 0)
    grew = np.flatnonzero(np.diff(result.num_models) > 0) + 1
    np.testing.assert_array_equal(np.unique(result.new_model_steps), grew)
    assert result.pass_rmse.shape == (result.num_passes,)
    summary = result.summary()
    assert summary["first_pass_rmse"] == result.pass_rmse[0]
    assert summary["max_error"] == result.errors.max()
    assert summary["num_models"] == result.num_models[-1]


# ---------------------------------------------------------------------------------- end to end


def test_solar_gp_learns_the_pentagon(arm):
    """Table I's pentagon, shrunk: 41 waypoints, M = 15, 40 optimiser iterations, 2 training passes.

    Measured over seeds 0-5: pass RMSE about [7.0-8.5, 0.15-0.22, 0.11-0.19] mm, max error 2.2-2.8 cm
    (first pass), one local model (the base model's lengthscales are about 1 m, so at w_gen = 0.8 the
    0.3 m pentagon stays in one partition). The 2 mm bound is ten times the worst frozen pass measured
    and below the paper's 4.5 mm.
    """
    waypoints = pentagon_path(arm, 41)
    model = SolarGP(num_inducing=15, w_gen=0.8, max_iters=40, seed=0)
    result = run_teleop(
        model,
        arm,
        waypoints,
        q0=Q0,
        num_init=25,
        train_every=8,
        num_train_passes=2,
        rng=np.random.default_rng(0),
    )

    assert_consistent(result, 41, arm)
    summary = result.summary()
    assert summary["frozen_rmse"] < 2e-3
    assert summary["frozen_rmse"] <= summary["first_pass_rmse"]
    assert summary["last_train_pass_rmse"] < summary["first_pass_rmse"]
    np.testing.assert_array_equal(result.update_steps, [7, 15, 23, 31, 39, 47, 55, 63, 71, 79, 81])
    assert result.failed_update_steps.size == 0
    assert summary["num_models"] == model.num_models == len(result.inducing_inputs)
    assert all(Z.shape == (15, 2) for Z in result.inducing_inputs)
    assert np.all(result.num_models[result.pass_index == 2] == model.num_models)


BASELINES = {
    "StreamingSparseGP": lambda: baselines.StreamingSparseGP(15, max_iters=30),
    "BatchSGPR": lambda: baselines.BatchSGPR(10, max_iters=20),
    "ExactGP": lambda: baselines.ExactGP(max_points=200, max_iters=30),
    "LocalGPR": lambda: baselines.LocalGPR(0.5, max_points_per_model=50, max_iters=30),
}


def test_every_baseline_is_covered():
    regressors = {name for name in baselines.__all__ if not name.endswith("Error")}
    assert set(BASELINES) == regressors


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_every_baseline_runs_through_the_loop(name, arm):
    """One training pass and a frozen pass on a 21-point pentagon.

    Measured frozen RMSE (seeds 0, 1): streaming sparse GP 0.6 mm, batch SGPR and exact GP 2 mm, local
    GPR 4-4.5 mm; first passes 2.1-2.5 cm.
    """
    waypoints = pentagon_path(arm, 21)
    model = BASELINES[name]()
    result = run_teleop(model, arm, waypoints, q0=Q0, num_init=20, train_every=10, num_train_passes=1, rng=0)

    assert_consistent(result, 21, arm)
    np.testing.assert_array_equal(result.update_steps, [9, 19, 20])
    summary = result.summary()
    assert summary["frozen_rmse"] < 1.5e-2
    assert summary["frozen_rmse"] < summary["first_pass_rmse"]
    assert summary["num_models"] == model.num_models
    if hasattr(model, "model") and hasattr(model.model, "Z"):
        assert [Z.shape for Z in result.inducing_inputs] == [np.shape(model.model.Z)]


# ---------------------------------------------------------------------------------- the loop itself


def test_initial_pairs_are_jittered_about_q0(arm):
    model = FakeModel(Q0)
    run_teleop(
        model,
        arm,
        pentagon_path(arm, 6),
        q0=Q0,
        num_init=12,
        init_jitter_degrees=2.0,
        num_train_passes=1,
        frozen_pass=False,
        rng=0,
    )

    X, Y = model.initial_pairs
    q_init = AngleEncoder(3).decode(Y)
    assert X.shape == (12, 2) and Y.shape == (12, 6)
    assert np.all(np.abs(q_init - Q0) <= np.deg2rad(2.0) + 1e-12)
    np.testing.assert_allclose(X, arm.fk(q_init))


def test_pairs_are_real_experience_and_updates_follow_the_schedule(arm):
    """Each training step buffers (FK(q_t), encode(q_t)); every train_every steps they are learned, the
    remainder at the end of the last training pass; the frozen pass learns nothing."""
    waypoints = pentagon_path(arm, 7)
    model = FakeModel([0.2, 0.8, 1.0])
    result = run_teleop(model, arm, waypoints, q0=Q0, train_every=4, num_train_passes=2, rng=0)

    assert model.update_calls == [4, 4, 4, 2]
    np.testing.assert_array_equal(result.update_steps, [3, 7, 11, 13])
    X = np.vstack([X for X, _ in model.learned])
    Y = np.vstack([Y for _, Y in model.learned])
    training = result.pass_index < 2
    np.testing.assert_allclose(X, result.reached[training])
    np.testing.assert_allclose(AngleEncoder(3).decode(Y), result.joint_commands[training])
    np.testing.assert_allclose(result.joint_commands, np.tile([0.2, 0.8, 1.0], (21, 1)))
    assert result.summary()["num_updates"] == 4


@pytest.mark.parametrize("error", [np.linalg.LinAlgError("not positive definite"), ValueError("bad batch")])
def test_a_failed_update_keeps_its_pairs_for_the_next(error, arm, caplog):
    waypoints = pentagon_path(arm, 10)
    model = FakeModel(Q0, failures={0: error})
    with caplog.at_level(logging.WARNING, logger="solar_gp.teleop.loop"):
        result = run_teleop(model, arm, waypoints, q0=Q0, train_every=3, num_train_passes=1, rng=0)

    assert model.update_calls == [3, 6, 3, 1]
    np.testing.assert_array_equal(result.failed_update_steps, [2])
    np.testing.assert_array_equal(result.update_steps, [5, 8, 9])
    assert sum(X.shape[0] for X, _ in model.learned) == 10
    np.testing.assert_allclose(np.vstack([X for X, _ in model.learned]), result.reached[:10])
    assert result.summary()["num_failed_updates"] == 1
    assert any(
        "failed" in record.getMessage() and record.levelno == logging.WARNING for record in caplog.records
    )


def test_an_unexpected_update_error_propagates(arm):
    model = FakeModel(Q0, failures={0: RuntimeError("a bug")})
    with pytest.raises(RuntimeError, match="a bug"):
        run_teleop(model, arm, pentagon_path(arm, 6), q0=Q0, train_every=2, rng=0)


def test_new_models_are_recorded_at_their_update(arm):
    model = FakeModel(Q0, new_models_at={1, 3})
    result = run_teleop(model, arm, pentagon_path(arm, 8), q0=Q0, train_every=2, num_train_passes=1, rng=0)

    np.testing.assert_array_equal(result.update_steps, [1, 3, 5, 7])
    np.testing.assert_array_equal(result.new_model_steps, [3, 7])
    np.testing.assert_array_equal(result.num_models, [1, 1, 1, 2, 2, 2, 2, 3] + [3] * 8)
    assert_consistent(result, 8, arm)


@pytest.mark.parametrize("use_snapshot", [True, False])
def test_predictions_come_from_a_snapshot_refreshed_after_each_update(use_snapshot, arm):
    model = SnapshotModel(Q0)
    result = run_teleop(
        model,
        arm,
        pentagon_path(arm, 6),
        q0=Q0,
        train_every=3,
        num_train_passes=1,
        use_snapshot=use_snapshot,
        rng=0,
    )

    if use_snapshot:
        assert model.num_predicts == 0
        assert len(model.snapshots) == 3
        assert [s.num_predicts for s in model.snapshots] == [3, 3, 6]
    else:
        assert model.num_predicts == 12 and not model.snapshots
    np.testing.assert_allclose(result.joint_commands[3], Q0 + 0.01)
    np.testing.assert_allclose(result.joint_commands[6:], np.tile(Q0 + 0.02, (6, 1)))


def test_sensor_noise_perturbs_the_recorded_pairs_not_the_tracking_error(arm):
    """The pair learned is (FK(q) + N(0, s_x^2 I), q + N(0, s_q^2 I)), drawn from the loop's generator
    after the initial jitter, position first; the errors stay ||x_t - FK(q_t)|| on the true pose."""
    waypoints = pentagon_path(arm, 6)
    position_noise, joint_noise_degrees = 0.002, 0.5
    model = FakeModel([0.2, 0.8, 1.0])
    result = run_teleop(
        model,
        arm,
        waypoints,
        q0=Q0,
        num_init=7,
        train_every=3,
        num_train_passes=2,
        position_noise=position_noise,
        joint_noise_degrees=joint_noise_degrees,
        rng=5,
    )

    expected = np.random.default_rng(5)
    arm.jitter(Q0, 7, 3.0, expected)
    x_noise, q_noise = [], []
    for _ in range(12):
        x_noise.append(position_noise * expected.standard_normal((1, 2)))
        q_noise.append(np.deg2rad(joint_noise_degrees) * expected.standard_normal((1, 3)))
    X = np.vstack([X for X, _ in model.learned])
    Y = np.vstack([Y for _, Y in model.learned])
    training = result.pass_index < 2
    np.testing.assert_allclose(X, result.reached[training] + np.vstack(x_noise), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        Y, AngleEncoder(3).encode(result.joint_commands[training] + np.vstack(q_noise))
    )
    assert np.all(X != result.reached[training])
    np.testing.assert_allclose(
        result.errors, np.linalg.norm(result.targets - arm.fk(result.joint_commands), axis=1)
    )


def test_zero_sensor_noise_records_the_exact_pose(arm):
    for noise in ({}, {"position_noise": 0.0, "joint_noise_degrees": 0.0}):
        model = FakeModel([0.2, 0.8, 1.0])
        result = run_teleop(model, arm, pentagon_path(arm, 5), q0=Q0, num_train_passes=1, rng=1, **noise)
        X, Y = (np.vstack(arrays) for arrays in zip(*model.learned))
        np.testing.assert_array_equal(X, result.reached[:5])
        np.testing.assert_array_equal(Y, AngleEncoder(3).encode(result.joint_commands[:5]))


def test_lowpass_filter_moves_joints_a_fraction_of_the_way(arm):
    target = np.array([0.5, 0.4, 1.3])
    coefficient = 0.2
    result = run_teleop(
        FakeModel(target),
        arm,
        pentagon_path(arm, 6),
        q0=Q0,
        train_every=3,
        num_train_passes=1,
        lowpass_coefficient=coefficient,
        rng=0,
    )

    remaining = (1 - coefficient) ** np.arange(1, 13)
    np.testing.assert_allclose(result.joint_commands, target + remaining[:, None] * (Q0 - target))


def test_joint_commands_are_clipped_to_the_limits(arm):
    limits = np.array([[-1.0, 1.0], [-0.5, 1.2], [-2.0, 2.0]])
    limited_arm = PlanarArm([0.4, 0.35, 0.25], limits)
    model = FakeModel([2.5, -1.0, 1.5])
    result = run_teleop(
        model, limited_arm, pentagon_path(arm, 6), q0=Q0, train_every=3, num_train_passes=1, rng=0
    )

    np.testing.assert_allclose(result.joint_commands, np.tile([1.0, -0.5, 1.5], (12, 1)))
    X, Y = model.learned[0]
    np.testing.assert_allclose(AngleEncoder(3).decode(Y), np.tile([1.0, -0.5, 1.5], (3, 1)))
    np.testing.assert_allclose(X, limited_arm.fk(np.tile([1.0, -0.5, 1.5], (3, 1))))


def test_passes_without_a_frozen_pass_or_without_training(arm):
    waypoints = pentagon_path(arm, 5)
    trained = run_teleop(
        FakeModel(Q0), arm, waypoints, q0=Q0, train_every=5, num_train_passes=2, frozen_pass=False, rng=0
    )
    frozen_only = run_teleop(FakeModel(Q0), arm, waypoints, q0=Q0, num_train_passes=0, rng=0)

    assert trained.num_passes == 2 and np.isnan(trained.summary()["frozen_rmse"])
    assert frozen_only.num_passes == 1 and frozen_only.update_steps.size == 0
    summary = frozen_only.summary()
    assert np.isnan(summary["last_train_pass_rmse"]) and np.isnan(summary["median_update_seconds"])
    assert summary["frozen_rmse"] == summary["first_pass_rmse"]


def test_last_training_pass_update_time_is_the_median_over_that_pass(arm):
    result = run_teleop(
        FakeModel(Q0), arm, pentagon_path(arm, 6), q0=Q0, train_every=3, num_train_passes=2, rng=0
    )
    assert result.update_steps.tolist() == [2, 5, 8, 11]  # two updates in each training pass
    timed = replace(result, update_seconds=np.array([1.0, 2.0, 4.0, 8.0]))

    summary = timed.summary()
    assert summary["last_train_pass_update_seconds"] == 6.0
    assert summary["median_update_seconds"] == 3.0


def test_inducing_inputs_of_a_model_without_any_are_empty(arm):
    result = run_teleop(FakeModel(Q0), arm, pentagon_path(arm, 4), q0=Q0, num_train_passes=1, rng=0)
    assert result.inducing_inputs == ()


BAD_OPTIONS = [
    ("waypoints", {"waypoints": np.zeros((5, 3))}),
    ("waypoints", {"waypoints": np.full((5, 2), np.nan)}),
    ("q0", {"q0": [0.1, 0.2]}),
    ("q0", {"q0": [0.1, 0.2, 4.0]}),
    ("num_init", {"num_init": 0}),
    ("num_init", {"num_init": 2.5}),
    ("init_jitter_degrees", {"init_jitter_degrees": -1.0}),
    ("init_jitter_degrees", {"init_jitter_degrees": np.inf}),
    ("train_every", {"train_every": 0}),
    ("num_train_passes", {"num_train_passes": -1}),
    ("frozen_pass", {"frozen_pass": "yes"}),
    ("num_train_passes", {"num_train_passes": 0, "frozen_pass": False}),
    ("lowpass_coefficient", {"lowpass_coefficient": 0.0}),
    ("lowpass_coefficient", {"lowpass_coefficient": 1.5}),
    ("lowpass_coefficient", {"lowpass_coefficient": True}),
    ("use_snapshot", {"use_snapshot": None}),
    ("position_noise", {"position_noise": -0.001}),
    ("position_noise", {"position_noise": np.nan}),
    ("joint_noise_degrees", {"joint_noise_degrees": np.inf}),
    ("joint_noise_degrees", {"joint_noise_degrees": "1"}),
    ("rng", {"rng": "seed"}),
    ("rng", {"rng": -1}),
]


@pytest.mark.parametrize(
    ("name", "options"), BAD_OPTIONS, ids=[f"{n}-{i}" for i, (n, _) in enumerate(BAD_OPTIONS)]
)
def test_bad_options_raise_value_error_naming_them(name, options, arm):
    model = FakeModel(Q0)
    arguments = {"waypoints": pentagon_path(arm, 5), "q0": Q0} | options
    with pytest.raises(ValueError, match=name):
        run_teleop(model, arm, **arguments)
    assert model.initial_pairs is None


def test_a_model_or_robot_of_the_wrong_kind_raises_type_error(arm):
    with pytest.raises(TypeError, match="model"):
        run_teleop(object(), arm, pentagon_path(arm, 5), q0=Q0)
    with pytest.raises(TypeError, match="robot"):
        run_teleop(FakeModel(Q0), "arm", pentagon_path(arm, 5), q0=Q0)
