"""``SimArmNode``: a simulated arm of :mod:`solar_gp.robots` as a ROS robot.

It stands where a real robot's driver would: it takes joint commands, moves there at once (clipped to
its joint limits) and publishes, at a fixed rate, its joint states and its end-effector position, both
stamped with the same measurement time.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..experiment.runner import TeleopConfig, build_robot
from .messages import MessageError, joint_state_message, joints_from_message, point_message
from .parameters import declare, sim_arm_defaults
from .status import DropLog

__all__ = ["SimArmNode"]


class SimArmNode(Node):
    """The config's arm: ``JointState`` commands in; joint states and end-effector position out.

    :param config: the teleoperation config: its robot, start pose ``q0`` and rate.
    :param node_name: the ROS node name.
    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, config: TeleopConfig, *, node_name: str = "solar_gp_sim_arm", **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self.robot = build_robot(config.robot)
        s = self.settings = declare(self, sim_arm_defaults(config))
        if len(s.joint_names) != self.robot.num_joints:
            raise ValueError(
                f"joint_names must name the arm's {self.robot.num_joints} joints, got {s.joint_names}"
            )
        q0 = np.asarray(s.initial_positions, dtype=float)
        if q0.shape != (self.robot.num_joints,):
            raise ValueError(f"initial_positions must hold {self.robot.num_joints} angles, got {q0.tolist()}")
        self._limits = s.joint_limits
        self.q = np.clip(q0, self._limits[:, 0], self._limits[:, 1])
        """The arm's joint angles [rad]."""
        self.drops = DropLog(self.get_logger())
        self._joint_publisher = self.create_publisher(JointState, s.joint_states_topic, 10)
        self._reached_publisher = self.create_publisher(PointStamped, s.reached_topic, 10)
        self.create_subscription(JointState, s.joint_command_topic, self._on_command, 10)
        self.create_timer(1.0 / s.rate_hz, self.publish_state)

    def _on_command(self, message: JointState) -> None:
        try:
            q = joints_from_message(message, self.settings.joint_names)
        except MessageError as err:
            self.drops.drop("joint_command", str(err))
            return
        self.q = np.clip(q, self._limits[:, 0], self._limits[:, 1])

    def publish_state(self) -> None:
        """Publish the joint states and the end-effector position, with one stamp (now)."""
        stamp = self.get_clock().now().nanoseconds
        self._joint_publisher.publish(joint_state_message(self.settings.joint_names, self.q, stamp))
        x = self.robot.fk(self.q)[0]
        self._reached_publisher.publish(point_message(x, stamp, self.settings.frame_id))
