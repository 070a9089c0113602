"""``PredictorNode``: commanded end-effector positions in, joint commands out, from the newest snapshot.

The node holds the newest :class:`~solar_gp.local.snapshot.PredictorSnapshot` received on the snapshot
topic (transient-local: a predictor started late gets the last one published) and answers every
command on its own, whatever the trainer is doing. Until the first snapshot arrives it publishes no
joint command, and says so in its log and its status. Snapshots are decoded in a thread of the node's
own, so the executor's callbacks (the commands) never wait for a decode, whatever the executor.
"""

from __future__ import annotations

import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8MultiArray

from ..encoding import AngleEncoder
from ..experiment.runner import TeleopConfig
from .messages import (
    MessageError,
    check_age,
    joint_state_message,
    point_from_message,
    snapshot_from_message,
    stamp_nanoseconds,
)
from .parameters import declare, predictor_defaults
from .scheduling import current_scheduling
from .status import OK, WARN, DropLog, status_message

__all__ = ["SNAPSHOT_QOS", "PredictorNode"]

SNAPSHOT_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
"""The snapshot topic's QoS: the last snapshot is kept for subscribers that join later."""


class PredictorNode(Node):
    """Answer each ``PointStamped`` target with a ``JointState`` command from the newest snapshot.

    Snapshots are decoded in a thread of the node's own (their callback only hands the message over),
    so a snapshot that takes long to decode does not hold up the commands, on any executor; the
    snapshot in use is swapped whole. The command carries the target's stamp (so a sender can match it
    to its target), the configured joint names and the decoded angles clipped to the joint limits,
    optionally low-pass filtered from the previous command. Targets that are not finite, unstamped or
    older than ``max_command_age`` are dropped with a logged reason.

    :param config: the teleoperation config whose robot gives the parameters' defaults.
    :param node_name: the ROS node name.
    :param kwargs: passed to :class:`rclpy.node.Node` (``cli_args``, ``parameter_overrides``, ...).
    """

    def __init__(self, config: TeleopConfig, *, node_name: str = "solar_gp_predictor", **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self.settings = declare(self, predictor_defaults(config))
        self._encoder = AngleEncoder(len(self.settings.joint_names))
        if not 0.0 < self.settings.lowpass_coefficient <= 1.0:
            raise ValueError(
                f"lowpass_coefficient must lie in (0, 1], got {self.settings.lowpass_coefficient}"
            )
        self.snapshot = None
        """The snapshot in use (None until the first arrives)."""
        self._snapshot_source_ns = 0
        self._previous_command: np.ndarray | None = None
        self.num_served = 0
        self._handling_seconds: deque[float] = deque(maxlen=1000)
        self.num_snapshots = 0
        self.drops = DropLog(self.get_logger())
        self._decoder = ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"{node_name}_decoder")
        s = self.settings
        self._command_publisher = self.create_publisher(JointState, s.joint_command_topic, 10)
        self._status_publisher = self.create_publisher(DiagnosticStatus, s.predictor_status_topic, 10)
        self.create_subscription(UInt8MultiArray, s.snapshot_topic, self._on_snapshot, SNAPSHOT_QOS)
        self.create_subscription(PointStamped, s.target_topic, self._on_target, 10)
        self.create_timer(1.0 / s.status_rate_hz, self.publish_status)
        self.get_logger().info(
            f"waiting for a model on '{s.snapshot_topic}': no joint command is published until one arrives"
        )

    @property
    def snapshot_age(self) -> float:
        """Seconds since the snapshot in use was published (inf without one)."""
        if self.snapshot is None:
            return float("inf")
        return (time.time_ns() - self._snapshot_source_ns) * 1e-9

    def _on_snapshot(self, message: UInt8MultiArray, info) -> None:
        self._decoder.submit(self._decode, message, info["source_timestamp"]).add_done_callback(self._decoded)

    def _decoded(self, future) -> None:
        """Log what a decode raised beyond a bad message (the thread would otherwise keep it silent)."""
        if not future.cancelled() and future.exception() is not None:
            error = future.exception()
            self.get_logger().error(f"decoding a snapshot failed: {type(error).__name__}: {error}")

    def _decode(self, message: UInt8MultiArray, source_ns: int) -> None:
        """In the decoder thread: check and decode a snapshot, then serve it."""
        try:
            snapshot = snapshot_from_message(message)
        except MessageError as err:
            self.drops.drop("snapshot", str(err))
            return
        expected = (self.settings.workspace_dim, self._encoder.output_dim)
        if (snapshot.input_dim, snapshot.output_dim) != expected:
            self.drops.drop(
                "snapshot",
                f"maps {snapshot.input_dim} -> {snapshot.output_dim} dimensions, expected {expected[0]} -> "
                f"{expected[1]}",
            )
            return
        first = self.snapshot is None
        self.snapshot = snapshot
        self._snapshot_source_ns = source_ns
        self.num_snapshots += 1
        if first:
            self.get_logger().info(f"first model received ({snapshot.num_models} local model(s)): serving")
            self.publish_status()

    def _on_target(self, message: PointStamped) -> None:
        start = time.perf_counter()
        s = self.settings
        try:
            check_age(message.header.stamp, self.get_clock().now().nanoseconds, s.max_command_age)
            x = point_from_message(message, s.workspace_dim)
        except MessageError as err:
            self.drops.drop("target", str(err))
            return
        if self.snapshot is None:
            self.drops.drop("target", "no model yet")
            return
        mean, _ = self.snapshot.predict(x[np.newaxis, :])
        q = self._encoder.decode(mean)[0]
        if self._previous_command is not None:
            q = self._previous_command + s.lowpass_coefficient * (q - self._previous_command)
        q = np.clip(q, s.joint_limits[:, 0], s.joint_limits[:, 1])
        self._previous_command = q
        self._command_publisher.publish(
            joint_state_message(s.joint_names, q, stamp_nanoseconds(message.header.stamp))
        )
        self.num_served += 1
        self._handling_seconds.append(time.perf_counter() - start)

    def destroy_node(self) -> None:
        """Stop the decoder thread (after the snapshot it decodes, if any), then the node."""
        self._decoder.shutdown(cancel_futures=True)
        super().destroy_node()

    def publish_status(self) -> None:
        """Publish the predictor's status: whether it has a model, its age, whether it is stale."""
        age = self.snapshot_age
        trainers = self.count_publishers(self.settings.snapshot_topic)
        stale = age > self.settings.max_snapshot_age
        if self.snapshot is None:
            level, text = WARN, "no model yet: publishing no joint command"
        elif stale:
            level = WARN
            text = (
                f"stale model: the snapshot in use is {age:.1f} s old (max_snapshot_age "
                f"{self.settings.max_snapshot_age:g} s); {trainers} trainer(s) publishing"
            )
        else:
            level, text = OK, "serving"
        if self.snapshot is not None and stale:
            self.get_logger().warning(text, throttle_duration_sec=5.0)
        values = {
            "has_model": self.snapshot is not None,
            "stale": self.snapshot is not None and stale,
            "snapshot_age": f"{age:.3f}",
            "snapshot_published_ns": self._snapshot_source_ns,
            "num_models": 0 if self.snapshot is None else self.snapshot.num_models,
            "snapshots_received": self.num_snapshots,
            "trainer_publishers": trainers,
            "commands_served": self.num_served,
            "scheduling": current_scheduling(),
            **_percentiles_ms("handling", self._handling_seconds),
            **self.drops.values(),
        }
        self._status_publisher.publish(status_message(self.get_name(), level, text, values))


def _percentiles_ms(name: str, seconds) -> dict:
    """``<name>_p50_ms`` and ``<name>_p99_ms`` of ``seconds`` (empty strings without any)."""
    if not seconds:
        return {f"{name}_p50_ms": "", f"{name}_p99_ms": ""}
    p50, p99 = np.percentile(np.fromiter(seconds, float), [50, 99]) * 1e3
    return {f"{name}_p50_ms": f"{p50:.3f}", f"{name}_p99_ms": f"{p99:.3f}"}
