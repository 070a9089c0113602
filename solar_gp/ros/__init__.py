"""SOLAR-GP on a robot: ROS 2 nodes for prediction and training (the extra ``solar_gp[ros]``).

- :class:`~solar_gp.ros.predictor.PredictorNode`: commanded end-effector positions in, joint commands
  out, from the newest snapshot; never waits for training.
- :class:`~solar_gp.ros.trainer.TrainerNode`: the robot's measured joint states and end-effector
  positions in, learned in the parallel runtime's trainer process, snapshots out.
- :class:`~solar_gp.ros.sim_arm.SimArmNode`: a simulated arm of :mod:`solar_gp.robots` as a ROS robot.

The nodes read their defaults from a teleoperation config (the YAML files of ``configs/``), so this
package sits beside :mod:`solar_gp.experiment`, under the command line. See docs/ros.md.
"""

from solar_gp.ros.predictor import PredictorNode
from solar_gp.ros.sim_arm import SimArmNode
from solar_gp.ros.trainer import TrainerNode

__all__ = ["PredictorNode", "SimArmNode", "TrainerNode"]
