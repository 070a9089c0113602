"""The ROS demo: sim arm, trainer and predictor in three processes, and a tester streaming a path.

:func:`run_demo` is the paper's teleoperation protocol over the middleware: the tester waits for the
predictor's first model (the trainer babbles and initialises it), streams the config's path for the
training passes at the command rate, pauses the trainer (the ``learning`` parameter) and streams one
frozen pass on the final snapshot. It measures each pass's tracking RMSE and the latency from each
command to its joint command (see docs/ros.md).
"""

from __future__ import annotations

import contextlib
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState

from ..experiment.runner import TeleopConfig, build_robot, build_waypoints
from ..metrics import rmse
from .launch import NodeFailure, isolated_environment, start_nodes, write_config
from .messages import MessageError, joints_from_message, point_message, stamp_nanoseconds
from .parameters import DEFAULT_RATE_HZ, TOPICS, robot_defaults
from .scheduling import Scheduling, scheduled
from .status import status_values

__all__ = ["TRAINER_NICENESS", "DemoResult", "DemoTester", "isolated_context", "run_demo"]

TRAINER_NICENESS = 10
"""The demo runs the trainer at this nice value, so the predictor gets the CPU first."""

_ONE_BLAS_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""The nodes' BLAS runs on one thread: single queries gain nothing from more, and the nodes share
the machine's cores."""


@dataclass(frozen=True)
class DemoResult:
    """What one demo measured, pass by pass (the frozen pass last).

    :param pass_rmse: [P] RMSE of the tracking error ``||x_t - FK(q_t)||`` of each pass [m].
    :param latencies: P arrays of the seconds from each command to its joint command.
    :param unanswered: [P] commands of each pass that got no joint command.
    :param num_train_passes: passes with the trainer learning.
    :param trainer_status: the trainer's last status values.
    :param predictor_status: the predictor's last status values.
    """

    pass_rmse: np.ndarray
    latencies: tuple[np.ndarray, ...]
    unanswered: np.ndarray
    num_train_passes: int
    trainer_status: dict
    predictor_status: dict

    def latency_percentiles(self, *, training: bool) -> tuple[float, float]:
        """The p50 and p99 latency [s] over the training passes (trainer busy) or the frozen pass."""
        passes = (
            self.latencies[: self.num_train_passes] if training else self.latencies[self.num_train_passes :]
        )
        values = np.concatenate(passes)
        return float(np.percentile(values, 50)), float(np.percentile(values, 99))


class DemoTester(Node):
    """The demo's tester: commands targets, records the joint commands, reads the nodes' status.

    :param config: the teleoperation config (robot and joint names).
    :param processes: node processes to check while waiting (a dead one raises :class:`NodeFailure`).
    :param trainer_name: the trainer node's name (for its ``learning`` parameter).
    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(
        self,
        config: TeleopConfig,
        *,
        processes=(),
        trainer_name: str = "solar_gp_trainer",
        **kwargs,
    ) -> None:
        super().__init__("solar_gp_tester", **kwargs)
        self.robot = build_robot(config.robot)
        self._joint_names = robot_defaults(config)["joint_names"]
        self.processes = list(processes)
        """The node processes checked while waiting (a dead one raises :class:`NodeFailure`)."""
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self)
        self._target_publisher = self.create_publisher(PointStamped, TOPICS["target_topic"], 10)
        self.create_subscription(JointState, TOPICS["joint_command_topic"], self._on_command, 100)
        self.create_subscription(JointState, TOPICS["joint_states_topic"], self._on_joint_state, 10)
        self.status = {"predictor": {}, "trainer": {}}
        """The last status values of the predictor and the trainer."""
        self.create_subscription(
            DiagnosticStatus, TOPICS["predictor_status_topic"], self._status_callback("predictor"), 10
        )
        self.create_subscription(
            DiagnosticStatus, TOPICS["trainer_status_topic"], self._status_callback("trainer"), 10
        )
        self._trainer_parameters = AsyncParameterClient(self, trainer_name)
        self._sent: dict[int, float] = {}
        self._answers: dict[int, tuple[float, np.ndarray]] = {}
        self.arm_pose: np.ndarray | None = None
        """The arm's last measured joint angles."""

    def _on_command(self, message: JointState) -> None:
        received = time.perf_counter()
        stamp = stamp_nanoseconds(message.header.stamp)
        if stamp in self._sent:
            try:
                self._answers[stamp] = (received, joints_from_message(message, self._joint_names))
            except MessageError as err:
                self.get_logger().error(f"malformed joint command: {err}")

    def _on_joint_state(self, message: JointState) -> None:
        with contextlib.suppress(MessageError):
            self.arm_pose = joints_from_message(message, self._joint_names)

    def _status_callback(self, kind: str):
        def record(message: DiagnosticStatus) -> None:
            self.status[kind] = status_values(message)

        return record

    def spin_until(self, condition, timeout: float, what: str) -> None:
        """Spin until ``condition()`` holds; :class:`NodeFailure` naming ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not condition():
            for process in self.processes:
                process.check()
            if time.monotonic() > deadline:
                raise NodeFailure(f"timed out after {timeout:g} s waiting for {what}")
            self._executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        """Handle callbacks for ``seconds``."""
        deadline = time.perf_counter() + seconds
        while (remaining := deadline - time.perf_counter()) > 0:
            self._executor.spin_once(timeout_sec=remaining)

    def stream(self, waypoints: np.ndarray, rate_hz: float, *, settle: float = 0.2):
        """Command each waypoint [d] in turn, one per tick of ``rate_hz``.

        The tracking error of a target is that of the joint command it got within its tick (of the
        arm's previous command or pose otherwise); latencies count answers up to ``settle`` s after
        the last tick too.

        :returns: ``(errors, latencies, unanswered)``: the tracking errors [P] [m], the latency [s] of
            each answered target, and the number of targets never answered.
        """
        for process in self.processes:
            process.check()
        q = self.arm_pose
        errors = np.empty(waypoints.shape[0])
        period = 1.0 / rate_hz
        sent: dict[int, float] = {}
        start = time.perf_counter()
        for i, x in enumerate(waypoints):
            stamp = self.get_clock().now().nanoseconds
            sent[stamp] = self._sent[stamp] = time.perf_counter()
            self._target_publisher.publish(point_message(x, stamp, "base"))
            self.spin_for(start + (i + 1) * period - time.perf_counter())
            if stamp in self._answers:
                q = self._answers[stamp][1]
            errors[i] = np.linalg.norm(x - self.robot.fk(q)[0])
        self.spin_for(settle)
        answers = {stamp: self._answers.pop(stamp) for stamp in sent if stamp in self._answers}
        for stamp in sent:
            del self._sent[stamp]
        latencies = np.array([answers[stamp][0] - sent[stamp] for stamp in sorted(answers)])
        return errors, latencies, len(sent) - len(answers)

    def set_learning(self, learning: bool, timeout: float) -> None:
        """Set the trainer's ``learning`` parameter; returns once the trainer has applied it."""
        if not self._trainer_parameters.wait_for_services(timeout_sec=timeout):
            raise NodeFailure(f"the trainer's parameter services did not appear within {timeout:g} s")
        future = self._trainer_parameters.set_parameters([Parameter("learning", value=learning)])
        self.spin_until(future.done, timeout, f"the trainer to apply learning := {learning}")
        result = future.result().results[0]
        if not result.successful:
            raise NodeFailure(f"the trainer refused learning := {learning}: {result.reason}")


@contextlib.contextmanager
def isolated_context(domain_id: int):
    """An rclpy context on the isolated graph of ``domain_id`` (see :func:`isolated_environment`)."""
    isolated = isolated_environment(domain_id, base={})
    saved = {name: os.environ.get(name) for name in isolated}
    os.environ.update(isolated)
    context = Context()
    try:
        rclpy.init(context=context, domain_id=domain_id)
        yield context
    finally:
        context.try_shutdown()
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def run_demo(
    config: TeleopConfig,
    workdir: str | os.PathLike,
    *,
    domain_id: int,
    init_timeout: float = 180.0,
    pause_timeout: float = 300.0,
    scheduling: dict[str, Scheduling] | None = None,
) -> DemoResult:
    """Run the demo on ``config`` in an isolated graph; the measurements.

    :param config: the case: robot, start pose, path, model, loop (``rate_hz``, default
        :data:`~solar_gp.ros.parameters.DEFAULT_RATE_HZ`; ``num_train_passes``; ``frozen_pass``).
    :param workdir: a directory for the config, the nodes' logs and the trainer's checkpoint.
    :param domain_id: the ROS domain id of the demo's graph.
    :param init_timeout: seconds to wait for the predictor's first model.
    :param pause_timeout: seconds to wait for the trainer to learn what is left when it is paused.
    :param scheduling: each node process's executor and priority, by kind (``"sim-arm"``,
        ``"trainer"``, ``"predictor"``; a kind not given gets :class:`~solar_gp.ros.scheduling.Scheduling`'s
        defaults), and under ``"tester"`` the priority of this process (the tester's) while the demo
        runs (default: unchanged); default: the trainer at nice :data:`TRAINER_NICENESS`.
    :raises NodeFailure: if a node process exits or a node does not do its part in time.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    scheduling = {"trainer": Scheduling(nice=TRAINER_NICENESS)} if scheduling is None else scheduling
    rate_hz = config.loop.rate_hz or DEFAULT_RATE_HZ
    config = replace(config, loop=replace(config.loop, rate_hz=rate_hz))
    config_path = write_config(config, workdir / "config.yaml")
    environment = {**isolated_environment(domain_id), **_ONE_BLAS_THREAD}
    checkpoint = workdir / "trainer_model.npz"
    checkpoint.unlink(missing_ok=True)
    parameters = {"sim-arm": {}, "trainer": {"checkpoint_path": str(checkpoint)}, "predictor": {}}
    processes = start_nodes(
        config_path, parameters, environment=environment, log_dir=workdir, scheduling=scheduling
    )
    try:
        with scheduled(scheduling.get("tester")), isolated_context(domain_id) as context:
            tester = DemoTester(config, processes=processes, context=context)
            try:
                return _stream_passes(tester, config, rate_hz, init_timeout, pause_timeout)
            finally:
                tester.destroy_node()
    finally:
        for process in processes:
            process.stop()


def _stream_passes(tester: DemoTester, config: TeleopConfig, rate_hz: float, init_timeout, pause_timeout):
    """The demo's protocol on a started graph (see :func:`run_demo`)."""
    robot = tester.robot
    waypoints = build_waypoints(config.trajectory, robot.fk(np.asarray(config.q0, dtype=float))[0])
    tester.spin_until(
        lambda: tester.status["predictor"].get("has_model") == "true" and tester.arm_pose is not None,
        init_timeout,
        "the predictor's first model",
    )
    errors, latencies, unanswered = [], [], []

    def run_pass() -> None:
        pass_errors, pass_latencies, pass_unanswered = tester.stream(waypoints, rate_hz)
        errors.append(pass_errors)
        latencies.append(pass_latencies)
        unanswered.append(pass_unanswered)

    for _ in range(config.loop.num_train_passes):
        run_pass()
    if config.loop.frozen_pass:
        paused_at = time.time_ns()
        tester.set_learning(False, pause_timeout)
        tester.spin_until(
            lambda: int(tester.status["predictor"].get("snapshot_published_ns", 0)) > paused_at,
            pause_timeout,
            "the predictor to receive the final snapshot",
        )
        run_pass()
    tester.spin_for(1.0)
    return DemoResult(
        pass_rmse=np.array([rmse(e) for e in errors]),
        latencies=tuple(latencies),
        unanswered=np.array(unanswered),
        num_train_passes=config.loop.num_train_passes,
        trainer_status=dict(tester.status["trainer"]),
        predictor_status=dict(tester.status["predictor"]),
    )
