"""Running the nodes: one node in this process, or each node in a process of its own.

:func:`spin_node` runs one node until it is interrupted (what ``solar-gp ros predictor|trainer|sim-arm``
does). :class:`NodeProcess` starts a node through that command in a child process, with the
environment of :func:`isolated_environment`: discovery kept on the local host and a domain id of its
own, so that demos and tests neither see nor disturb another ROS graph.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import subprocess
import sys
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException

from ..experiment.config import to_mapping
from ..experiment.runner import TeleopConfig
from .predictor import PredictorNode
from .scheduling import Scheduling, apply_scheduling, make_executor
from .sim_arm import SimArmNode
from .trainer import TrainerNode

__all__ = [
    "NODES",
    "SWITCH_INTERVAL",
    "NodeFailure",
    "NodeProcess",
    "default_domain_id",
    "isolated_environment",
    "spin_node",
    "start_nodes",
    "write_config",
]

logger = logging.getLogger(__name__)

NODES = {"predictor": PredictorNode, "trainer": TrainerNode, "sim-arm": SimArmNode}
"""The node class of each ``solar-gp ros`` command."""


SWITCH_INTERVAL = 0.001
"""Python's thread switch interval in a node process [s] (the interpreter's default is 0.005)."""


class NodeFailure(RuntimeError):
    """A node process exited while it was needed, or a node did not do its part in time."""


def default_domain_id() -> int:
    """A domain id for a demo, 50..99, from the process id (so that runs side by side do not meet)."""
    return 50 + os.getpid() % 50


def isolated_environment(domain_id: int, base: dict | None = None) -> dict[str, str]:
    """The environment of an isolated graph: Fast DDS, discovery on this host only, ``domain_id``.

    :param domain_id: the ROS domain id, 0 to 101 (each domain is its own graph).
    :param base: the environment to start from (default: this process's).
    """
    if not 0 <= domain_id <= 101:
        raise ValueError(f"domain_id must lie in 0..101, got {domain_id}")
    return {
        **(os.environ if base is None else base),
        "ROS_DOMAIN_ID": str(domain_id),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
    }


def spin_node(
    kind: str, config: TeleopConfig, ros_args: list[str], scheduling: Scheduling | None = None
) -> int:
    """Run the node ``kind`` (a key of :data:`NODES`) until interrupted; the exit code.

    The process takes ``scheduling``'s priority before ROS starts (so the middleware's threads have
    it too) and runs the node on its executor. Python switches threads every
    :data:`SWITCH_INTERVAL` s, so a thread in pure-Python work (a predictor decoding a snapshot) holds
    up a command by no more than that.

    :param ros_args: ROS command-line arguments (``--ros-args -p name:=value -r from:=to ...``).
    :param scheduling: the executor and priority (default: :class:`Scheduling`'s defaults).
    """
    scheduling = Scheduling() if scheduling is None else scheduling
    in_effect = apply_scheduling(scheduling)
    if scheduling.fifo_priority is not None and scheduling.executor == "multi-threaded":
        logger.warning(
            "SCHED_FIFO with the multi-threaded executor measured slower than normal priority "
            "(docs/ros.md, 'What was measured'): use --executor single-threaded"
        )
    rclpy.init(args=["solar-gp", *ros_args])
    sys.setswitchinterval(SWITCH_INTERVAL)
    node = None
    try:
        node = NODES[kind](config)
        node.get_logger().info(f"running on the {scheduling.executor} executor at {in_effect}")
        rclpy.spin(node, executor=make_executor(scheduling.executor))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def write_config(config: TeleopConfig, path: str | os.PathLike) -> Path:
    """Write ``config`` as YAML at ``path`` (for node processes started on it); the path."""
    path = Path(path)
    path.write_text(yaml.safe_dump(json.loads(json.dumps(to_mapping(config))), sort_keys=False))
    return path


class NodeProcess:
    """One node in a child process (``python -m solar_gp.cli ros KIND``), its output in a log file.

    The node runs in a session (process group) of its own, so that stopping or killing it also ends
    the processes it started (a trainer's process and fork server).

    :param kind: a key of :data:`NODES`.
    :param config_path: the YAML config the node starts on.
    :param environment: the child's environment (e.g. :func:`isolated_environment`).
    :param log_path: where the node's output goes.
    :param parameters: ROS parameters of the node, by name.
    :param scheduling: the node's executor and priority (a trainer at nice 10 leaves the CPU to the
        predictor when both need it); default :class:`Scheduling`'s defaults.
    """

    def __init__(
        self,
        kind: str,
        config_path: str | os.PathLike,
        *,
        environment: dict[str, str],
        log_path: str | os.PathLike,
        parameters: dict | None = None,
        scheduling: Scheduling | None = None,
    ) -> None:
        if kind not in NODES:
            raise ValueError(f"kind must be one of {sorted(NODES)}, got {kind!r}")
        self.kind = kind
        self.log_path = Path(log_path)
        scheduling = Scheduling() if scheduling is None else scheduling
        arguments = [sys.executable, "-m", "solar_gp.cli", "ros", kind, "--config", str(config_path)]
        arguments += [*scheduling.arguments(), "--"]
        if parameters:
            arguments.append("--ros-args")
            for name, value in parameters.items():
                arguments += ["-p", f"{name}:={_parameter_text(value)}"]
        with open(self.log_path, "wb") as log:
            self._process = subprocess.Popen(
                arguments,
                env=environment,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )

    @property
    def pid(self) -> int:
        """The process id."""
        return self._process.pid

    @property
    def returncode(self) -> int | None:
        """The exit code, or None while the process runs."""
        return self._process.poll()

    def check(self) -> None:
        """:class:`NodeFailure` (with the end of the node's log) if the process has exited."""
        code = self.returncode
        if code is not None:
            raise NodeFailure(
                f"the {self.kind} node exited with code {code}; its log ends:\n{self.log_tail()}"
            )

    def log_tail(self, num_lines: int = 15) -> str:
        """The last lines of the node's output."""
        lines = self.log_path.read_text(errors="replace").splitlines()
        return "\n".join(lines[-num_lines:])

    def kill(self) -> None:
        """Kill the node at once (SIGKILL), as a crash would, with every process it started."""
        self._kill_group()
        self._process.wait()

    def stop(self, timeout: float = 10.0) -> int:
        """Interrupt the node (SIGINT), kill it if still running after ``timeout`` s, then kill what it
        left running (its process group); the node's exit code."""
        if self._process.poll() is None:
            self._process.send_signal(signal.SIGINT)
            try:
                self._process.wait(timeout)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        self._kill_group()
        return self._process.returncode

    def _kill_group(self) -> None:
        """SIGKILL the node's process group: the node and whatever it started that is still alive."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self._process.pid, signal.SIGKILL)


def start_nodes(
    config_path: str | os.PathLike,
    parameters: dict[str, dict],
    *,
    environment: dict[str, str],
    log_dir: str | os.PathLike,
    scheduling: dict[str, Scheduling] | None = None,
) -> list[NodeProcess]:
    """A :class:`NodeProcess` for each kind ``parameters`` names, in its order.

    :param parameters: each node's ROS parameters, by kind (``{}`` for none).
    :param log_dir: where each node's log goes, as ``<kind>.log``.
    :param scheduling: the executor and priority of each node, by kind (default: the defaults).
    """
    scheduling = scheduling or {}
    return [
        NodeProcess(
            kind,
            config_path,
            environment=environment,
            log_path=Path(log_dir) / f"{kind}.log",
            parameters=node_parameters,
            scheduling=scheduling.get(kind),
        )
        for kind, node_parameters in parameters.items()
    ]


def _parameter_text(value) -> str:
    """A parameter value as ``-p name:=value`` takes it (YAML, on one line)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()
