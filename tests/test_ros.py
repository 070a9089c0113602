"""Tests of solar_gp.ros: message checks, pairing, and the nodes over the real middleware.

Every graph runs on its own domain id with discovery kept on this host (``isolated_context``,
``isolated_environment``). Unit tests build messages directly; node tests spin nodes in this process or
start them as processes of their own (``NodeProcess``), as a robot would run them.
"""

import functools
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import MultiArrayDimension, UInt8MultiArray

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, build_robot, build_waypoints, run_case, shrunk
from solar_gp.local import SolarGP
from solar_gp.local.snapshot import PredictorSnapshot
from solar_gp.ros import PredictorNode, TrainerNode
from solar_gp.ros.demo import DemoTester, isolated_context, run_demo
from solar_gp.ros.launch import NodeFailure, NodeProcess, isolated_environment, start_nodes, write_config
from solar_gp.ros.messages import (
    MessageError,
    check_age,
    joint_state_message,
    joints_from_message,
    point_from_message,
    point_message,
    snapshot_from_message,
    snapshot_message,
    stamp_message,
    stamp_nanoseconds,
)
from solar_gp.ros.pairing import TimestampPairer
from solar_gp.ros.parameters import predictor_defaults, sim_arm_defaults, trainer_defaults
from solar_gp.ros.predictor import SNAPSHOT_QOS
from solar_gp.ros.scheduling import EXECUTORS, Scheduling, current_scheduling, make_executor
from solar_gp.ros.status import status_values

PENTAGON = os.path.join(os.path.dirname(__file__), os.pardir, "configs", "table1", "pentagon.yaml")

_DOMAIN_BASE = os.getpid() % 8 * 6
"""Each test run takes six domain ids of its own (0..47; the demo's default ids are 50..99)."""


def _domain(offset: int) -> int:
    return _DOMAIN_BASE + offset


def _streamed_until(tester, waypoints, condition, what: str, *, attempts: int = 3, wait: float = 20.0):
    """Stream the path until ``condition()`` holds, waiting up to ``wait`` s after each stream.

    On a busy machine the middleware now and then delivers a burst of measurements late (seen: a
    stream's pairs too few for the trainer's next batch, targets dropped as older than
    max_message_age), so a test that needs something to happen streams again, up to ``attempts`` times.
    """
    for _ in range(attempts):
        tester.stream(waypoints, 20.0)
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            if condition():
                return
            tester.spin_for(0.1)
    raise AssertionError(f"no {what} after {attempts} streams of the path")


def _answers_a_whole_stream(tester, waypoints, attempts: int = 3) -> bool:
    """Whether some stream of the path, of up to ``attempts``, had every target answered (late answers
    counted); see :func:`_streamed_until` for why one stream is not enough."""
    return any(tester.stream(waypoints, 20.0, settle=2.0)[2] == 0 for _ in range(attempts))


def _solar_model() -> SolarGP:
    """A small SolarGP from 2-D positions to the sines and cosines of three joints (the pentagon's)."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (30, 2))
    q = np.column_stack([X.sum(1), X[:, 0] - X[:, 1], X[:, 1]])
    model = SolarGP(num_inducing=10, max_iters=5, seed=0)
    model.initialize(X, np.hstack([np.sin(q), np.cos(q)]))
    return model


def _solar_snapshot() -> PredictorSnapshot:
    return _solar_model().snapshot()


# ------------------------------------------------------------------------------------------- messages


def test_stamps_round_trip_through_time_messages():
    for ns in (1, 1_500_000_000, 1_797_331_406_426_663_464):
        assert stamp_nanoseconds(stamp_message(ns)) == ns


def test_check_age_accepts_fresh_and_rejects_stale_future_and_unset_stamps():
    now = 1_000 * 10**9
    assert check_age(stamp_message(now - 10**8), now, 0.5) == pytest.approx(0.1)
    with pytest.raises(MessageError, match="stale"):
        check_age(stamp_message(now - 10**9), now, 0.5)
    with pytest.raises(MessageError, match="future"):
        check_age(stamp_message(now + 10**9), now, 0.5)
    with pytest.raises(MessageError, match="unset"):
        check_age(stamp_message(0), now, 0.5)


def test_points_round_trip_in_two_and_three_dimensions():
    planar = point_message([0.1, -0.2], 5, "base")
    assert planar.header.frame_id == "base" and planar.point.z == 0.0
    np.testing.assert_array_equal(point_from_message(planar, 2), [0.1, -0.2])
    spatial = point_message([0.1, -0.2, 0.3], 5, "base")
    np.testing.assert_array_equal(point_from_message(spatial, 3), [0.1, -0.2, 0.3])


def test_point_with_nan_is_rejected_but_unused_z_is_ignored():
    message = point_message([0.1, 0.2], 5, "base")
    message.point.z = math.nan
    np.testing.assert_array_equal(point_from_message(message, 2), [0.1, 0.2])
    with pytest.raises(MessageError, match="not finite"):
        point_from_message(message, 3)


def test_joints_are_taken_by_name_from_a_whole_robot_state():
    message = joint_state_message(["head", "q3", "q1", "q2"], [9.0, 0.3, 0.1, 0.2], 5)
    np.testing.assert_array_equal(joints_from_message(message, ["q1", "q2", "q3"]), [0.1, 0.2, 0.3])


def test_unnamed_joints_must_match_the_joint_count():
    message = JointState(position=[0.1, 0.2, 0.3])
    np.testing.assert_array_equal(joints_from_message(message, ["a", "b", "c"]), [0.1, 0.2, 0.3])
    with pytest.raises(MessageError, match="expected 4"):
        joints_from_message(message, ["a", "b", "c", "d"])


@pytest.mark.parametrize(
    "names, positions, match",
    [
        (["q1", "q2"], [0.1, 0.2], "missing"),
        (["q1", "q2", "q3"], [0.1, 0.2], "3 joint names but 2 positions"),
        (["q1", "q2", "q3"], [0.1, math.nan, 0.3], "not finite"),
        (["q1", "q2", "q3"], [0.1, math.inf, 0.3], "not finite"),
    ],
)
def test_malformed_joint_states_are_rejected(names, positions, match):
    message = JointState(name=names, position=positions)
    with pytest.raises(MessageError, match=match):
        joints_from_message(message, ["q1", "q2", "q3"])


def test_snapshot_message_round_trips_without_pickle():
    snapshot = _solar_snapshot()
    message = snapshot_message(snapshot)
    assert message.layout.dim[0].size == len(message.data)
    assert b"pickle" not in message.data.tobytes() and message.data.tobytes()[:2] == b"PK"  # an npz
    received = snapshot_from_message(message)
    X = np.random.default_rng(1).uniform(-1, 1, (5, 2))
    for a, b in zip(snapshot.predict(X), received.predict(X)):
        np.testing.assert_array_equal(a, b)


def test_corrupted_or_foreign_snapshot_messages_are_rejected():
    message = snapshot_message(_solar_snapshot())
    data = bytearray(message.data.tobytes())
    data[len(data) // 2] ^= 0xFF
    message.data = bytes(data)
    with pytest.raises(MessageError, match="do not load"):
        snapshot_from_message(message)
    foreign = UInt8MultiArray(data=b"abc")
    foreign.layout.dim = [MultiArrayDimension(label="image", size=3, stride=3)]
    with pytest.raises(MessageError, match="not a snapshot"):
        snapshot_from_message(foreign)


# -------------------------------------------------------------------------------------------- pairing


def test_pairer_matches_the_closest_partner_within_the_tolerance():
    pairer = TimestampPairer(tolerance=0.005)
    q1, q2, x = np.array([1.0]), np.array([2.0]), np.array([0.5, 0.5])
    assert pairer.add_joints(1_000_000_000, q1) is None
    assert pairer.add_joints(1_004_000_000, q2) is None
    pair = pairer.add_position(1_003_000_000, x)
    assert pair[0] is x and pair[1] is q2


def test_pairer_leaves_messages_too_far_apart_unpaired_and_forgets_them():
    pairer = TimestampPairer(tolerance=0.005, horizon=1.0)
    assert pairer.add_joints(1_000_000_000, np.array([1.0])) is None
    assert pairer.add_position(1_010_000_000, np.zeros(2)) is None
    assert pairer.num_unpaired == 0
    assert pairer.add_joints(2_100_000_000, np.array([2.0])) is None
    assert pairer.num_unpaired == 2  # both earlier messages waited longer than the horizon


def test_pairer_rejects_bad_settings():
    with pytest.raises(ValueError, match="tolerance"):
        TimestampPairer(tolerance=-1.0)
    with pytest.raises(ValueError, match="horizon"):
        TimestampPairer(tolerance=0.5, horizon=0.1)


# ---------------------------------------------------------------------------------------- parameters


def test_parameter_defaults_come_from_the_config():
    config = load_config(TeleopConfig, PENTAGON)
    predictor, trainer, arm = predictor_defaults(config), trainer_defaults(config), sim_arm_defaults(config)
    assert predictor["joint_names"] == ["q1", "q2", "q3"] == arm["joint_names"]
    assert predictor["workspace_dim"] == 2 and predictor["lowpass_coefficient"] == 1.0
    assert trainer["min_batch"] == config.loop.train_every and trainer["num_init"] == config.loop.num_init
    assert arm["initial_positions"] == list(config.q0)
    assert trainer["joint_states_topic"] == "joint_states" and predictor["target_topic"] == "solar_gp/target"
    assert trainer["max_restarts"] == config.loop.max_restarts


# ---------------------------------------------------------------------------------------- scheduling


@pytest.mark.parametrize(
    "options, match",
    [
        ({"executor": "static"}, "executor must be one of"),
        ({"fifo_priority": 0}, r"fifo_priority must be None or an integer in 1\.\.99"),
        ({"fifo_priority": 100}, r"fifo_priority must be None or an integer in 1\.\.99"),
        ({"nice": 20}, r"nice must be an integer in -20\.\.19"),
    ],
)
def test_scheduling_rejects_what_the_system_does_not_offer(options, match):
    with pytest.raises(ValueError, match=match):
        Scheduling(**options)


def test_scheduling_becomes_the_node_commands_options():
    from solar_gp.cli import build_parser

    scheduling = Scheduling(executor="single-threaded", fifo_priority=40, nice=-2)
    args = build_parser().parse_args(["ros", "predictor", *scheduling.arguments(), "--"])
    assert (args.executor, args.fifo_priority, args.nice) == ("single-threaded", 40, -2)
    assert "--fifo-priority" not in Scheduling().arguments()


def test_every_executor_runs_a_node():
    with isolated_context(_domain(0)) as context:
        for name in EXECUTORS:
            executor = make_executor(name, context=context)
            node = Node(f"executor_probe_{name.replace('-', '_')}", context=context)
            ticks = []
            node.create_timer(0.01, functools.partial(ticks.append, 1))
            executor.add_node(node)
            deadline = time.monotonic() + 5.0
            while len(ticks) < 3 and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            executor.remove_node(node)  # before the executor stops, so that no task of it is left
            node.destroy_node()
            executor.shutdown()
            assert len(ticks) >= 3, name


def _fifo_permitted(priority: int) -> bool:
    """Whether a process started here may take SCHED_FIFO ``priority`` (tried in a child process)."""
    code = f"import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param({priority}))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


_SCHEDULING_PROBE = """
import logging, os, sys
logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(message)s")
from solar_gp.ros.scheduling import Scheduling, apply_scheduling, current_scheduling, scheduled
if sys.argv[1] == "refused":
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")
    os.sched_setscheduler = os.setpriority = refuse
print(apply_scheduling(Scheduling(fifo_priority=7, nice=-3)))
print(apply_scheduling(Scheduling(nice=5)))
if sys.argv[1] == "granted":
    with scheduled(Scheduling(fifo_priority=7)) as inside:
        print(inside)
    print(current_scheduling())
"""


def test_apply_scheduling_sets_the_policy_explicitly_and_warns_when_not_permitted():
    """In child processes (a test must not change its own priority); a refusal is a clear warning."""

    def probe(mode):
        run = subprocess.run(
            [sys.executable, "-c", _SCHEDULING_PROBE, mode], capture_output=True, text=True, timeout=60
        )
        assert run.returncode == 0, run.stderr
        return run.stdout.splitlines(), run.stderr

    lines, errors = probe("granted")
    if _fifo_permitted(7):  # then back to the normal policy: a FIFO parent's node does not stay FIFO
        assert lines == ["SCHED_FIFO 7", "SCHED_OTHER nice 5", "SCHED_FIFO 7", "SCHED_OTHER nice 5"]
        assert not errors
    else:
        assert lines[1:] == ["SCHED_OTHER nice 5"] * 3 and "cannot run at SCHED_FIFO priority 7" in errors
    lines, errors = probe("refused")
    before = current_scheduling()
    assert lines == [before, before]
    assert "cannot run at SCHED_FIFO priority 7" in errors and "needs CAP_SYS_NICE" in errors
    assert "cannot set nice 5" in errors


# --------------------------------------------------------------------------- nodes in this process


@pytest.fixture
def graph():
    """A context on an isolated graph, an executor, and a helper node to publish from."""
    with isolated_context(_domain(0)) as context:
        executor = SingleThreadedExecutor(context=context)
        helper = Node("test_helper", context=context)
        executor.add_node(helper)
        nodes = [helper]

        def add(node):
            nodes.append(node)
            executor.add_node(node)
            return node

        def spin(seconds=0.0, until=lambda: False):
            deadline = time.monotonic() + seconds
            while time.monotonic() < deadline and not until():
                executor.spin_once(timeout_sec=0.02)

        yield context, helper, add, spin
        for node in nodes:
            node.destroy_node()


def test_topic_names_are_parameters(graph):
    context, _, add, _ = graph
    config = load_config(TeleopConfig, PENTAGON)
    node = add(
        PredictorNode(
            config, context=context, parameter_overrides=[Parameter("target_topic", value="robot/goal")]
        )
    )
    topics = {subscription.topic_name for subscription in node.subscriptions}
    assert "/robot/goal" in topics and "/solar_gp/target" not in topics


def test_predictor_publishes_nothing_without_a_model_and_drops_bad_targets(graph):
    context, helper, add, spin = graph
    config = load_config(TeleopConfig, PENTAGON)
    predictor = add(PredictorNode(config, context=context))
    commands, statuses = [], []
    helper.create_subscription(JointState, "solar_gp/joint_command", commands.append, 10)
    helper.create_subscription(DiagnosticStatus, "solar_gp/predictor_status", statuses.append, 10)
    targets = helper.create_publisher(PointStamped, "solar_gp/target", 10)
    snapshots = helper.create_publisher(UInt8MultiArray, "solar_gp/snapshot", SNAPSHOT_QOS)
    spin(1.0, until=lambda: helper.count_subscribers("solar_gp/target") > 0)

    now = helper.get_clock().now().nanoseconds
    targets.publish(point_message([0.3, 0.5], now, "base"))
    spin(2.0, until=lambda: statuses and status_values(statuses[-1])["has_model"] == "false")
    spin(0.3)
    assert not commands and predictor.drops.counts["target"] == 1
    assert "no model" in statuses[-1].message

    snapshots.publish(snapshot_message(_solar_snapshot()))
    spin(3.0, until=lambda: predictor.snapshot is not None)
    now = helper.get_clock().now().nanoseconds
    nan_target = point_message([0.3, 0.5], now, "base")
    nan_target.point.y = math.nan
    for bad in (nan_target, point_message([0.3, 0.5], now - 5 * 10**9, "base")):
        targets.publish(bad)
    good = point_message([0.3, 0.5], now, "base")
    targets.publish(good)
    spin(3.0, until=lambda: commands)
    spin(0.3)
    assert len(commands) == 1 and predictor.drops.counts["target"] == 3
    command = commands[0]
    assert stamp_nanoseconds(command.header.stamp) == now and list(command.name) == ["q1", "q2", "q3"]
    q = np.array(command.position)
    expected = predictor.snapshot.predict(np.array([[0.3, 0.5]]))[0][0]
    np.testing.assert_allclose(np.sin(q), expected[:3] / np.hypot(expected[:3], expected[3:]), atol=1e-12)


def test_trainer_drops_malformed_and_stale_measurements_and_learns_only_good_pairs(graph):
    context, helper, add, spin = graph
    config = load_config(TeleopConfig, PENTAGON)
    trainer = add(
        TrainerNode(
            config,
            context=context,
            parameter_overrides=[Parameter("babble", value=False), Parameter("num_init", value=100)],
            start_method="spawn",  # no trainer process starts here: no fork server either
        )
    )
    joints = helper.create_publisher(JointState, "joint_states", 10)
    reached = helper.create_publisher(PointStamped, "solar_gp/reached", 10)
    spin(
        2.0,
        until=lambda: (
            helper.count_subscribers("joint_states") and helper.count_subscribers("solar_gp/reached")
        ),
    )
    robot = build_robot(config.robot)
    names = ["q1", "q2", "q3"]
    good = [np.array([0.3, 0.9, 0.9]) + 0.01 * k for k in range(4)]
    now = helper.get_clock().now().nanoseconds
    stamps = [now + k * 20_000_000 for k in range(12)]
    for k, q in enumerate(good):  # good pairs: same stamp on both topics
        joints.publish(joint_state_message(names, q, stamps[k]))
        reached.publish(point_message(robot.fk(q)[0], stamps[k], "base"))
    bad_joints = [
        joint_state_message(names[:2], [0.1, 0.2], stamps[4]),  # wrong joint count
        joint_state_message(names, [0.1, math.nan, 0.3], stamps[5]),  # NaN
        joint_state_message(names, [0.1, 0.2, 0.3], now - 5 * 10**9),  # stale
        JointState(position=[0.1, 0.2]),  # unnamed, wrong count (and unstamped)
    ]
    for k, message in enumerate(bad_joints):
        joints.publish(message)
        reached.publish(point_message([0.5, 0.5], stamps[4 + k], "base"))
    nan_point = point_message([0.5, 0.5], stamps[9], "base")
    nan_point.point.x = math.nan
    joints.publish(joint_state_message(names, [0.2, 0.2, 0.2], stamps[9]))
    reached.publish(nan_point)
    spin(5.0, until=lambda: sum(trainer.drops.counts.values()) >= 5 and len(trainer._init_pairs) >= 4)
    spin(0.3)
    assert trainer.drops.counts["joint_states"] == 4 and trainer.drops.counts["reached"] == 1
    learned = np.array([q for _, q in trainer._init_pairs])
    np.testing.assert_allclose(learned, np.array(good))
    np.testing.assert_allclose(np.array([x for x, _ in trainer._init_pairs]), robot.fk(np.array(good)))


def test_a_subscriber_that_joins_later_without_history_is_sent_the_last_snapshot(graph, tmp_path):
    """The trainer publishes its last snapshot again when the snapshot topic gains a subscriber, so a
    predictor gets it even when the middleware's transient-local copy does not reach it: here a
    volatile subscriber, which the middleware sends no earlier message, joins after the only publish."""
    context, helper, add, spin = graph
    config = load_config(TeleopConfig, PENTAGON)
    model = _solar_model()
    model.save(tmp_path / "model.npz")
    trainer = add(
        TrainerNode(
            config,
            context=context,
            parameter_overrides=[
                Parameter("babble", value=False),
                Parameter("learning", value=False),
                Parameter("checkpoint_path", value=str(tmp_path / "model.npz")),
            ],
            start_method="spawn",
        )
    )
    spin(1.0)
    assert trainer.num_published == 1
    received = []
    volatile = QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
    )
    helper.create_subscription(UInt8MultiArray, "solar_gp/snapshot", received.append, volatile)
    spin(5.0, until=lambda: received)
    assert len(received) == 1 and trainer.num_published == 2
    X = np.random.default_rng(1).uniform(-1, 1, (5, 2))
    for a, b in zip(snapshot_from_message(received[0]).predict(X), model.snapshot().predict(X)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    spin(0.5)
    assert len(received) == 1  # once per subscriber that joins, not at every poll


def test_only_learning_changes_while_the_trainer_runs(graph):
    context, _, add, _ = graph
    config = load_config(TeleopConfig, PENTAGON)
    trainer = add(
        TrainerNode(
            config,
            context=context,
            parameter_overrides=[Parameter("babble", value=False)],
            start_method="spawn",
        )
    )
    refused = trainer.set_parameters([Parameter("min_batch", value=5)])[0]
    assert not refused.successful and "read at start" in refused.reason
    assert trainer.get_parameter("min_batch").value == config.loop.train_every
    assert trainer.set_parameters([Parameter("learning", value=False)])[0].successful
    assert trainer.learning is False


# ---------------------------------------------------------------------- nodes in processes of their own


def _small_pentagon(num_train_passes: int = 3) -> TeleopConfig:
    config = shrunk(load_config(TeleopConfig, PENTAGON), num_points=30, num_train_passes=num_train_passes)
    return replace(config, loop=replace(config.loop, rate_hz=20.0))


REALTIME = {
    "predictor": Scheduling(executor="single-threaded", fifo_priority=50),
    "tester": Scheduling(fifo_priority=50),
    "trainer": Scheduling(nice=10),
}
"""The predictor and the tester at a real-time priority, the trainer niced (docs/ros.md, "Latency")."""


def _frozen_pass_ratio(config: TeleopConfig, tmp_path, domain_id: int) -> tuple[float, float]:
    ros = run_demo(config, tmp_path, domain_id=domain_id, scheduling=REALTIME)
    assert ros.unanswered.sum() == 0
    in_process = run_case(config, config.seeds[0])
    print(
        f"frozen-pass RMSE: through ROS {ros.pass_rmse[-1]:.2e} m, "
        f"in process {in_process.pass_rmse[-1]:.2e} m"
    )
    return ros.pass_rmse[-1], in_process.pass_rmse[-1]


@pytest.mark.slow
def test_pentagon_learned_from_scratch_through_ros_tracks_as_well_as_the_parallel_runtime(tmp_path):
    """Slow: both runs learn in wall-clock time, so their frozen passes (about 0.1 mm at the package's
    defaults) vary with the machine's load. With the predictor and the tester at normal priority it
    failed in 2 of 4 runs on a loaded 2-core machine (late joint commands); at real-time priority
    (``REALTIME``) it passed 4 of 4, the largest ratio 1.97: what remains is the spread of learning in
    wall-clock time (docs/ros.md, "What was measured"). So it runs with the reproduction runs."""
    ros, in_process = _frozen_pass_ratio(_small_pentagon(), tmp_path, _domain(1))
    assert ros <= 2 * in_process


@pytest.mark.slow
def test_full_table1_pentagon_through_ros_tracks_as_well_as_the_parallel_runtime(tmp_path):
    config = load_config(TeleopConfig, PENTAGON)
    config = replace(config, loop=replace(config.loop, rate_hz=20.0))
    ros, in_process = _frozen_pass_ratio(config, tmp_path, _domain(2))
    assert ros <= 2 * in_process


def test_predictor_outlives_a_killed_trainer_and_a_restarted_trainer_resumes(tmp_path):
    config = _small_pentagon()
    domain = _domain(3)
    config_path = write_config(config, tmp_path / "config.yaml")
    environment = isolated_environment(domain)
    checkpoint = tmp_path / "model.npz"

    def start(kind, scheduling=None, **parameters):
        return NodeProcess(
            kind,
            config_path,
            environment=environment,
            log_path=tmp_path / f"{kind}.log",
            parameters=parameters,
            scheduling=scheduling,
        )

    # The predictor at a real-time priority, as deployed (docs/ros.md, "Latency"): at normal priority
    # one full-suite run of 2 cores left targets unanswered in each of the three streams after the kill.
    realtime = Scheduling(executor="single-threaded", fifo_priority=10)
    processes = [start("sim-arm"), start("trainer", checkpoint_path=str(checkpoint))]
    processes.append(start("predictor", realtime, max_snapshot_age=2.0))
    try:
        with isolated_context(domain) as context:
            tester = DemoTester(config, processes=processes, context=context)
            published = []
            tester.create_subscription(UInt8MultiArray, "solar_gp/snapshot", published.append, SNAPSHOT_QOS)
            trainer = lambda: tester.status["trainer"]  # noqa: E731
            tester.spin_until(lambda: tester.status["predictor"].get("has_model") == "true", 120, "a model")
            waypoints = build_waypoints(config.trajectory, tester.robot.fk(np.array(config.q0))[0])
            _streamed_until(tester, waypoints, lambda: int(trainer().get("updates", 0)) >= 1, "update")
            tester.spin_for(3.0)  # the arm stands still: no update is under way after this
            before = snapshot_from_message(published[-1])

            killed = processes.pop(1)
            killed.kill()
            tester.processes.remove(killed)
            tester.spin_until(
                lambda: tester.status["predictor"].get("stale") == "true",
                30,
                "the predictor to report the stale model",
            )
            assert _answers_a_whole_stream(tester, waypoints)  # the predictor keeps serving its last snapshot
            received = int(tester.status["predictor"]["snapshots_received"])

            processes.append(start("trainer", checkpoint_path=str(checkpoint)))
            tester.processes.append(processes[-1])
            tester.spin_until(
                lambda: (
                    int(tester.status["predictor"].get("snapshots_received", 0)) > received
                    and tester.status["predictor"].get("stale") == "false"
                ),
                60,
                "the restarted trainer's snapshot",
            )
            assert trainer()["has_model"] == "true" and trainer()["initial_pairs"] == "0"
            resumed = snapshot_from_message(published[-1])
            X = waypoints[::5]
            for a, b in zip(before.predict(X), resumed.predict(X)):
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
            tester.destroy_node()
    finally:
        for process in processes:
            process.stop()


def test_the_trainer_node_restarts_its_killed_trainer_process_until_max_restarts(tmp_path):
    """The trainer process killed: the node restarts it with the pairs not yet learned, which it learns;
    killed once more than ``max_restarts`` allows, the node gives up and says so, the predictor serves."""
    config = _small_pentagon()
    config_path = write_config(config, tmp_path / "config.yaml")
    environment = isolated_environment(_domain(5))
    parameters = {"sim-arm": {}, "trainer": {"max_restarts": 1}, "predictor": {}}
    scheduling = {"predictor": Scheduling(executor="single-threaded", fifo_priority=10)}
    processes = start_nodes(
        config_path, parameters, environment=environment, log_dir=tmp_path, scheduling=scheduling
    )
    try:
        with isolated_context(_domain(5)) as context:
            tester = DemoTester(config, processes=processes, context=context)
            status = lambda: tester.status["trainer"]  # noqa: E731
            count = lambda key: int(status().get(key) or 0)  # noqa: E731
            tester.spin_until(lambda: tester.status["predictor"].get("has_model") == "true", 120, "a model")
            expected = "SCHED_FIFO 10" if _fifo_permitted(10) else "SCHED_OTHER nice 0"
            assert tester.status["predictor"]["scheduling"] == expected  # the predictor's executor thread
            waypoints = build_waypoints(config.trajectory, tester.robot.fk(np.array(config.q0))[0])
            _streamed_until(
                tester, waypoints, lambda: count("updates") >= 1 and status()["trainer_pid"], "update"
            )
            for i in range(10):  # fewer than min_batch pairs wait once the arm stands still: get some
                tester.spin_for(1.5)
                if count("waiting_pairs"):
                    break
                tester.stream(waypoints[i : i + 1], 20.0)
            first_pid, updates, waiting = count("trainer_pid"), count("updates"), count("waiting_pairs")
            assert 0 < waiting < config.loop.train_every

            os.kill(first_pid, signal.SIGKILL)
            tester.spin_until(
                lambda: count("trainer_restarts") == 1 and count("trainer_pid") not in (0, first_pid),
                60,
                "the node to restart its trainer",
            )
            assert count("trainer_faults") == 1 and "died" in status()["last_fault"]
            assert status()["gave_up"] == "false" and count("resent_pairs") == waiting
            _streamed_until(
                tester, waypoints, lambda: count("updates") > updates, "update of the restarted trainer"
            )
            learned_before = count("updated_pairs")

            os.kill(count("trainer_pid"), signal.SIGKILL)
            tester.spin_until(lambda: status().get("gave_up") == "true", 60, "the node to give up")
            assert count("trainer_faults") == 2 and count("trainer_restarts") == 1
            assert count("updated_pairs") >= learned_before > 0
            # every pair sent to be learned was learned once, or is reported unlearned: none lost or doubled
            assert count("learned_pairs") == count("updated_pairs") + count("unlearned_pairs")
            assert count("waiting_pairs") == 0 and status()["trainer_pid"] == ""
            paused = count("paused_pairs")
            assert _answers_a_whole_stream(tester, waypoints)  # the predictor keeps serving the last snapshot
            tester.spin_until(lambda: count("paused_pairs") > paused, 10, "pairs measured after giving up")
            assert count("learned_pairs") == count("updated_pairs") + count("unlearned_pairs")
            tester.destroy_node()
    finally:
        for process in processes:
            process.stop()


def test_a_node_that_fails_is_reported(tmp_path):
    config = replace(_small_pentagon(), model=replace(_small_pentagon().model, kind="exact_gp", params={}))
    config_path = write_config(config, tmp_path / "config.yaml")
    process = NodeProcess(
        "trainer",
        config_path,
        environment=isolated_environment(_domain(4)),
        log_path=tmp_path / "trainer.log",
    )
    deadline = time.monotonic() + 60
    while process.returncode is None and time.monotonic() < deadline:
        time.sleep(0.1)
    with pytest.raises(NodeFailure, match="model with snapshots"):
        process.check()


# ----------------------------------------------------------------------------------------- the CLI


def test_node_commands_pass_ros_arguments_after_a_double_dash():
    from solar_gp.cli import build_parser

    args = build_parser().parse_args(
        ["ros", "predictor", "--config", "c.yaml", "--", "--ros-args", "-p", "max_snapshot_age:=2.0"]
    )
    assert args.node == "predictor" and args.config == "c.yaml"
    assert args.ros_args == ["--ros-args", "-p", "max_snapshot_age:=2.0"]


def test_the_cli_works_without_ros_and_says_what_to_install():
    code = (
        "import sys\n"
        "sys.modules['rclpy'] = None  # as if ROS 2 were not installed\n"
        "from solar_gp.cli import build_parser, main\n"
        "assert build_parser().parse_args(['run']).command == 'run'\n"
        "main(['ros', 'trainer'])\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "pip install 'solar_gp[ros]'" in run.stderr
