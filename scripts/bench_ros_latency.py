"""Command -> joint command latency over ROS 2: the predictor node beside a busy trainer, against the
middleware's own round trip, for several ways of scheduling the predictor, side by side in one run.

For each setup (``--setups``), two graphs, each on an isolated domain (discovery on this host only):

1. the floor: an echo node answers each target (``PointStamped``) with a fixed ``JointState`` carrying
   its stamp: the round trip through the middleware and two Python nodes, with no prediction;
2. ``solar-gp ros demo`` on the config: sim arm, trainer and predictor in processes of their own; the
   latency of the training passes (the trainer learning beside the predictor) and of the frozen pass.

The tester sends one target per tick of the config's rate and times each answer (the same
:class:`~solar_gp.ros.demo.DemoTester` in both graphs). In every setup the trainer runs at nice
``--trainer-nice``; the echo node and the tester get the predictor's executor and priority.

Setups (see docs/ros.md, "Latency"):

- ``default``: the predictor on the multi-threaded executor at normal priority;
- ``single``: the predictor on the single-threaded executor, at normal priority;
- ``realtime``: the predictor on the single-threaded executor at SCHED_FIFO ``--fifo-priority``, the
  tester and the echo node too;
- ``realtime-multi``: as ``realtime``, on the multi-threaded executor.

    python scripts/bench_ros_latency.py [--config configs/table1/pentagon.yaml] [--rate 50]
        [--setups default,single,realtime,realtime-multi] [--fifo-priority 50] [--trainer-nice 10]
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
from solar_gp.ros.scheduling import Scheduling, apply_scheduling, make_executor, scheduled

ROOT = Path(__file__).resolve().parent.parent


SETUPS = {
    "default": lambda priority: Scheduling(),
    "single": lambda priority: Scheduling(executor="single-threaded"),
    "realtime": lambda priority: Scheduling(executor="single-threaded", fifo_priority=priority),
    "realtime-multi": lambda priority: Scheduling(executor="multi-threaded", fifo_priority=priority),
}
"""The predictor's scheduling in each setup, given ``--fifo-priority``."""


def echo(joint_names: list[str], scheduling: Scheduling) -> None:
    """The floor's echo node: answer each target at once with a fixed joint command of its stamp."""
    apply_scheduling(scheduling)
    rclpy.init()
    node = Node("latency_echo")
    publisher = node.create_publisher(JointState, TOPICS["joint_command_topic"], 10)

    def answer(target: PointStamped) -> None:
        publisher.publish(
            JointState(header=target.header, name=joint_names, position=[0.0] * len(joint_names))
        )

    node.create_subscription(PointStamped, TOPICS["target_topic"], answer, 10)
    try:
        rclpy.spin(node, executor=make_executor(scheduling.executor))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def floor_latencies(
    config: TeleopConfig, domain_id: int, rate_hz: float, num_passes: int, scheduling: Scheduling
) -> np.ndarray:
    """The echo round trips [s] of ``num_passes`` passes over the config's path at ``rate_hz``."""
    robot = build_robot(config.robot)
    q0 = np.asarray(config.q0, dtype=float)
    waypoints = build_waypoints(config.trajectory, robot.fk(q0)[0])
    process = subprocess.Popen(
        [
            sys.executable,
            __file__,
            "--echo-scheduling",
            scheduling.executor,
            str(scheduling.fifo_priority or 0),
            "--echo",
            *robot.joint_names,
        ],
        env=isolated_environment(domain_id),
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
    return f"{label:44s} {p50:8.2f} {p99:8.2f} {top:8.2f} {seconds.size:8d}"


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "table1" / "pentagon.yaml")
    parser.add_argument("--rate", type=float, help="command rate [Hz] (default: the config's, else 50)")
    parser.add_argument(
        "--domain-id", type=int, default=60 + os.getpid() % 20 * 2, help="first of two domain ids"
    )
    parser.add_argument("--setups", default=",".join(SETUPS), help=f"comma-separated, of {list(SETUPS)}")
    parser.add_argument("--fifo-priority", type=int, default=50, help="the realtime setup's priority")
    parser.add_argument("--trainer-nice", type=int, default=TRAINER_NICENESS, help="the trainer's nice value")
    parser.add_argument("--echo-scheduling", nargs=2, help=argparse.SUPPRESS)  # executor, priority (0: none)
    parser.add_argument("--echo", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo:
        executor, priority = args.echo_scheduling
        echo(args.echo, Scheduling(executor=executor, fifo_priority=int(priority) or None))
        return
    setups = args.setups.split(",")
    unknown = sorted(set(setups) - set(SETUPS))
    if unknown:
        parser.error(f"unknown setup(s) {unknown}; choose among {list(SETUPS)}")
    config = load_config(TeleopConfig, args.config)
    rate_hz = args.rate or config.loop.rate_hz or 50.0
    config = replace(config, loop=replace(config.loop, rate_hz=rate_hz))
    num_passes = config.loop.num_train_passes + int(config.loop.frozen_pass)
    print(
        f"case {config.name}, {rate_hz:g} Hz, {num_passes} passes of {config.trajectory.num_points} targets; "
        f"trainer at nice {args.trainer_nice}; load average {os.getloadavg()[0]:.1f} at the start"
    )
    print(f"{'command -> joint command [ms]':44s} {'p50':>8s} {'p99':>8s} {'max':>8s} {'count':>8s}")
    for setup in setups:
        predictor = SETUPS[setup](args.fifo_priority)
        tester_scheduling = Scheduling(fifo_priority=predictor.fifo_priority)
        with scheduled(tester_scheduling) as tester:
            floor = floor_latencies(config, args.domain_id, rate_hz, num_passes, predictor)
        with tempfile.TemporaryDirectory(prefix="solar_gp_ros_bench_") as workdir:
            scheduling = {
                "trainer": Scheduling(nice=args.trainer_nice),
                "predictor": predictor,
                "tester": tester_scheduling,
            }
            result = run_demo(config, workdir, domain_id=args.domain_id + 1, scheduling=scheduling)
        label = (
            f"[{setup}: {predictor.executor}, {result.predictor_status.get('scheduling')}; tester {tester}]"
        )
        print(label)
        print(row("  echo node (middleware floor)", floor))
        print(
            row("  predictor, trainer learning", np.concatenate(result.latencies[: result.num_train_passes]))
        )
        if config.loop.frozen_pass:
            paused = np.concatenate(result.latencies[result.num_train_passes :])
            print(row("  predictor, trainer paused", paused))
        status = result.predictor_status
        print(
            f"  predictor's own handling of a command (last {min(1000, int(status['commands_served']))}): "
            f"p50 {status['handling_p50_ms']} ms, p99 {status['handling_p99_ms']} ms"
        )
        print(
            f"  RMSE per pass [mm]: {np.round(result.pass_rmse * 1e3, 2)}; unanswered "
            f"{result.unanswered.tolist()}; trainer: {result.trainer_status['updates']} updates, "
            f"{result.trainer_status['num_models']} models; load average {os.getloadavg()[0]:.1f}"
        )


if __name__ == "__main__":
    main()
