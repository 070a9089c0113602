"""Command -> joint command latency over ROS 2: the predictor node beside a busy trainer, against the
middleware's own round trip.

Two graphs, each on an isolated domain (discovery on this host only), measured in one run:

1. the floor: an echo node answers each target (``PointStamped``) with a fixed ``JointState`` carrying
   its stamp: the round trip through the middleware and two Python nodes, with no prediction;
2. ``solar-gp ros demo`` on the config: sim arm, trainer and predictor in processes of their own; the
   latency of the training passes (the trainer learning beside the predictor) and of the frozen pass.

The tester sends one target per tick of the config's rate and times each answer (the same
:class:`~solar_gp.ros.demo.DemoTester` in both graphs).

    python scripts/bench_ros_latency.py [--config configs/table1/pentagon.yaml] [--rate 50] [--priority 10]
"""

import argparse
import os
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, build_robot, build_waypoints
from solar_gp.ros.demo import TRAINER_NICENESS, DemoTester, isolated_context, run_demo
from solar_gp.ros.launch import isolated_environment
from solar_gp.ros.parameters import TOPICS

ROOT = Path(__file__).resolve().parent.parent


def echo(joint_names: list[str]) -> None:
    """The floor's echo node: answer each target at once with a fixed joint command of its stamp."""
    rclpy.init()
    node = Node("latency_echo")
    publisher = node.create_publisher(JointState, TOPICS["joint_command_topic"], 10)

    def answer(target: PointStamped) -> None:
        publisher.publish(
            JointState(header=target.header, name=joint_names, position=[0.0] * len(joint_names))
        )

    node.create_subscription(PointStamped, TOPICS["target_topic"], answer, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def floor_latencies(config: TeleopConfig, domain_id: int, rate_hz: float, num_passes: int) -> np.ndarray:
    """The echo round trips [s] of ``num_passes`` passes over the config's path at ``rate_hz``."""
    robot = build_robot(config.robot)
    q0 = np.asarray(config.q0, dtype=float)
    waypoints = build_waypoints(config.trajectory, robot.fk(q0)[0])
    process = subprocess.Popen(
        [sys.executable, __file__, "--echo", *robot.joint_names], env=isolated_environment(domain_id)
    )
    try:
        with isolated_context(domain_id) as context:
            tester = DemoTester(config, context=context)
            tester.arm_pose = q0
            tester.spin_until(
                lambda: tester.count_subscribers(TOPICS["target_topic"]) > 0, 60, "the echo node"
            )
            tester.spin_for(1.0)
            latencies = [tester.stream(waypoints, rate_hz)[1] for _ in range(num_passes)]
            tester.destroy_node()
    finally:
        process.terminate()
        process.wait()
    return np.concatenate(latencies)


def row(label: str, seconds: np.ndarray) -> str:
    """One line of the table: p50, p99 and maximum of ``seconds`` in milliseconds, and their count."""
    p50, p99, top = np.percentile(seconds, [50, 99, 100]) * 1e3
    return f"{label:34s} {p50:8.2f} {p99:8.2f} {top:8.2f} {seconds.size:8d}"


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "table1" / "pentagon.yaml")
    parser.add_argument("--rate", type=float, help="command rate [Hz] (default: the config's, else 50)")
    parser.add_argument(
        "--domain-id", type=int, default=60 + os.getpid() % 20, help="first of two domain ids"
    )
    parser.add_argument(
        "--priority",
        type=int,
        default=0,
        help="raise the predictor's, the echo node's and this tester's priority by this much (nice -N; "
        "needs the privilege to do so), as a robot would run its control nodes",
    )
    parser.add_argument("--echo", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo:
        echo(args.echo)
        return
    if args.priority:
        os.nice(-args.priority)  # the tester; the echo node inherits it
    config = load_config(TeleopConfig, args.config)
    rate_hz = args.rate or config.loop.rate_hz or 50.0
    config = replace(config, loop=replace(config.loop, rate_hz=rate_hz))
    num_passes = config.loop.num_train_passes + int(config.loop.frozen_pass)
    floor = floor_latencies(config, args.domain_id, rate_hz, num_passes)
    with tempfile.TemporaryDirectory(prefix="solar_gp_ros_bench_") as workdir:
        niceness = {"trainer": TRAINER_NICENESS, "predictor": -args.priority}
        result = run_demo(config, workdir, domain_id=args.domain_id + 1, niceness=niceness)
    training = np.concatenate(result.latencies[: result.num_train_passes])
    print(
        f"case {config.name}, {rate_hz:g} Hz, {num_passes} passes of {config.trajectory.num_points} targets; "
        f"trainer at nice +{TRAINER_NICENESS}, predictor and tester at nice -{args.priority}"
    )
    print(f"{'command -> joint command [ms]':34s} {'p50':>8s} {'p99':>8s} {'max':>8s} {'count':>8s}")
    print(row("echo node (middleware floor)", floor))
    print(row("predictor, trainer learning", training))
    if config.loop.frozen_pass:
        print(row("predictor, trainer paused", np.concatenate(result.latencies[result.num_train_passes :])))
    status = result.predictor_status
    print(
        f"predictor's own handling of a command (last {min(1000, int(status['commands_served']))}): p50 "
        f"{status['handling_p50_ms']} ms, p99 {status['handling_p99_ms']} ms"
    )
    print(
        f"RMSE per pass [mm]: {np.round(result.pass_rmse * 1e3, 2)}; unanswered {result.unanswered.tolist()}"
    )
    print(
        f"trainer: {result.trainer_status['updates']} updates, {result.trainer_status['num_models']} models"
    )


if __name__ == "__main__":
    main()
