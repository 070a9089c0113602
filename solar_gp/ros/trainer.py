"""``TrainerNode``: the robot's measured joint states and end-effector positions in, snapshots out.

The node pairs the two measurement streams by timestamp (:class:`~solar_gp.ros.pairing.TimestampPairer`),
learns the pairs in the parallel runtime's trainer process (:class:`~solar_gp.teleop.runtime.Trainer`)
and publishes each new :class:`~solar_gp.local.snapshot.PredictorSnapshot` on the snapshot topic,
transient-local, in the package's saved format.

Starting without a model, it first babbles: it commands poses jittered about the arm's first measured
pose (the paper's initialisation, ``num_init`` poses within ``init_jitter_degrees``) and initialises
the model on the pairs measured there. With ``checkpoint_path`` set, the trainer process saves the
model there after every update, and a trainer started again loads it and resumes where the last
published snapshot left off. The ``learning`` parameter pauses learning at run time: the pairs waiting
are learned, the final snapshot published, and new pairs ignored until it is set again.

When the trainer process dies, the node restarts it from the model of its last good update with every
pair not yet learned (:meth:`~solar_gp.teleop.runtime.Trainer.restart`), up to ``max_restarts`` times,
logging each fault and reporting it on the status topic; after one fault more it gives up: learning
stops, the last snapshot stays published, and the status says so (level ERROR).
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.forkserver
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8MultiArray

from ..encoding import AngleEncoder
from ..experiment.runner import MODELS, TeleopConfig, build_model, build_robot
from ..teleop.runtime import Trainer
from ..teleop.trainers import Restarts, TrainerError
from .messages import (
    MessageError,
    check_age,
    joint_state_message,
    joints_from_message,
    point_from_message,
    snapshot_message,
    stamp_nanoseconds,
)
from .pairing import TimestampPairer
from .parameters import declare, trainer_defaults
from .predictor import SNAPSHOT_QOS
from .status import ERROR, OK, WARN, DropLog, status_message

__all__ = ["TrainerNode"]

_TRAINER_MODULES = ["solar_gp.ros.trainer", "solar_gp.teleop.runtime", "solar_gp.local"]
"""What the fork server imports once, so that each trainer process it forks starts at once."""


class TrainerNode(Node):
    """Learn from the robot's measurements in a trainer process; publish every new snapshot.

    :param config: the teleoperation config: robot, model, loop settings (the parameters' defaults).
    :param node_name: the ROS node name.
    :param start_method: ``multiprocessing`` start method of the trainer process. The default,
        ``"forkserver"``, forks it from a clean server process started (and importing the package)
        when the node starts, so the trainer process is up at once when the model is ready; forking
        this process itself (``"fork"``) is unsafe while the middleware's threads run.
    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(
        self,
        config: TeleopConfig,
        *,
        node_name: str = "solar_gp_trainer",
        start_method: str = "forkserver",
        **kwargs,
    ) -> None:
        model_class = MODELS.get(config.model.kind)
        if model_class is None or not hasattr(model_class, "snapshot"):
            raise ValueError(f"model.kind must be a model with snapshots (solar), got {config.model.kind!r}")
        super().__init__(node_name, **kwargs)
        self._trainer: Trainer | None = None
        self._starting: Future | None = None
        self._background = ThreadPoolExecutor(max_workers=1, thread_name_prefix=node_name)
        self.robot = build_robot(config.robot)
        s = self.settings = declare(self, trainer_defaults(config))
        if len(s.joint_names) != self.robot.num_joints:
            raise ValueError(
                f"joint_names must name the arm's {self.robot.num_joints} joints, got {s.joint_names}"
            )
        if s.checkpoint_path and not hasattr(model_class, "load"):
            raise ValueError(f"checkpoint_path is set but {model_class.__name__} cannot be saved")
        self._config = config
        self._model_class = model_class
        self._start_method = start_method
        if start_method == "forkserver":
            multiprocessing.set_forkserver_preload(_TRAINER_MODULES)
            multiprocessing.forkserver.ensure_running()
        self._encoder = AngleEncoder(self.robot.num_joints)
        self._rng = np.random.default_rng(s.seed)
        self._pairer = TimestampPairer(tolerance=s.pair_tolerance, horizon=max(1.0, s.pair_tolerance))
        self.model = None
        """The model, once initialised or loaded (while learning, the trainer process holds its copy)."""
        self.learning = s.learning
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._init_pairs: list[tuple[np.ndarray, np.ndarray]] = []
        self._last_q: np.ndarray | None = None
        self._babble_center: np.ndarray | None = None
        self._published = None
        self._reports_seen = 0
        self.counts = dict.fromkeys(
            (
                "pairs",
                "repeated_pairs",
                "paused_pairs",
                "learned_pairs",
                "updated_pairs",
                "unlearned_pairs",
                "updates",
                "failed_updates",
                "trainer_faults",
                "trainer_restarts",
                "resent_pairs",
            ),
            0,
        )
        """Pairs measured; of them, skipped as repeats or while not learning, and sent to be learned; of
        those, learned in a (successful) update, and left unlearned by a trainer that gave up; updates,
        failed updates; trainer processes that died, restarts, and the pairs restarts sent again."""
        self._restarts = Restarts(s.max_restarts)
        self.gave_up = False
        """Whether the trainer died once more than ``max_restarts`` allows (learning then stops)."""
        self.last_fault = ""
        self.num_published = 0
        self.drops = DropLog(self.get_logger())

        self._snapshot_publisher = self.create_publisher(UInt8MultiArray, s.snapshot_topic, SNAPSHOT_QOS)
        self._snapshot_subscribers = 0
        self._status_publisher = self.create_publisher(DiagnosticStatus, s.trainer_status_topic, 10)
        self._command_publisher = self.create_publisher(JointState, s.joint_command_topic, 10)
        self.create_subscription(JointState, s.joint_states_topic, self._on_joint_state, 100)
        self.create_subscription(PointStamped, s.reached_topic, self._on_reached, 100)
        self.create_timer(1.0 / s.poll_rate_hz, self._poll)
        self.create_timer(1.0 / s.status_rate_hz, self.publish_status)
        self._babble_timer = self.create_timer(1.0 / s.babble_rate_hz, self._babble) if s.babble else None
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        if s.checkpoint_path and Path(s.checkpoint_path).exists():
            self.model = model_class.load(s.checkpoint_path)
            self.get_logger().info(
                f"resumed from {s.checkpoint_path}: {self.model.num_models} local model(s)"
            )
            self._stop_babbling()
            self._publish(self.model.snapshot())
            if self.learning:
                self._start_trainer()
        else:
            self.get_logger().info(
                f"no model yet: initialising on the first {s.num_init} measured pairs"
                + (" (babbling about the first measured pose)" if s.babble else "")
            )

    def _on_joint_state(self, message: JointState) -> None:
        q = self._measurement(message, "joint_states", joints_from_message, self.settings.joint_names)
        if q is None:
            return
        if self._babble_center is None:
            self._babble_center = q
        pair = self._pairer.add_joints(stamp_nanoseconds(message.header.stamp), q)
        if pair is not None:
            self._learn(*pair)

    def _on_reached(self, message: PointStamped) -> None:
        x = self._measurement(message, "reached", point_from_message, self.robot.workspace_dim)
        if x is None:
            return
        pair = self._pairer.add_position(stamp_nanoseconds(message.header.stamp), x)
        if pair is not None:
            self._learn(*pair)

    def _measurement(self, message, kind: str, read, *args) -> np.ndarray | None:
        """``read(message, *args)`` if the message is fresh and well formed; None (dropped) otherwise."""
        try:
            check_age(message.header.stamp, self.get_clock().now().nanoseconds, self.settings.max_message_age)
            return read(message, *args)
        except MessageError as err:
            self.drops.drop(kind, str(err))
            return None

    def _learn(self, x: np.ndarray, q: np.ndarray) -> None:
        """Learn one measured pair: position x [d], joint angles q [n]."""
        self.counts["pairs"] += 1
        if not self.learning or self.gave_up:
            self.counts["paused_pairs"] += 1
            return
        if self._last_q is not None and np.max(np.abs(q - self._last_q)) < self.settings.min_joint_change:
            self.counts["repeated_pairs"] += 1
            return
        self._last_q = q
        if self.model is None and self._starting is None:
            self._init_pairs.append((x, q))
            if len(self._init_pairs) >= self.settings.num_init:
                self._initialize()
            return
        X, Y = x[np.newaxis, :], self._encoder.encode(q[np.newaxis, :])
        self.counts["learned_pairs"] += 1
        if self._trainer is None:
            self._pending.append((X, Y))
            return
        try:
            self._trainer.submit(X, Y)
        except TrainerError as err:  # the trainer keeps the pair: a restart resends it
            self._recover(err)

    def _initialize(self) -> None:
        """Initialise a model on the initial pairs and start its trainer process, in the background."""
        X = np.array([x for x, _ in self._init_pairs])
        Y = self._encoder.encode(np.array([q for _, q in self._init_pairs]))
        self._init_pairs.clear()
        self._stop_babbling()
        self._starting = self._background.submit(self._new_trainer, X, Y)

    def _start_trainer(self) -> None:
        """Start a trainer process on the model, in the background (pairs wait until it is up)."""
        self._starting = self._background.submit(self._new_trainer, None, None)

    def _new_trainer(self, X, Y) -> tuple:
        """In the background thread: the model (initialised on X, Y if given) and its trainer."""
        model = self.model
        if X is not None:
            np.random.seed(self.settings.seed)
            model = build_model(self._config.model, self.settings.seed)
            model.initialize(X, Y)
            self.get_logger().info(f"model initialised on {X.shape[0]} measured pairs")
        path = self.settings.checkpoint_path
        if path:
            model.save(path)
        learner = _CheckpointedModel(model, path) if path else model
        return model, Trainer(learner, min_batch=self.settings.min_batch, start_method=self._start_method)

    def _finish_starting(self) -> None:
        """Take the started trainer (re-raising what failed), publish its snapshot, send the waiting pairs."""
        starting, self._starting = self._starting, None
        self.model, self._trainer = starting.result()
        self._reports_seen = 0
        self._publish(self._trainer.last_snapshot)
        if self._pending:
            X, Y = (np.vstack(arrays) for arrays in zip(*self._pending))
            self._pending.clear()
            try:
                self._trainer.submit(X, Y)
            except TrainerError as err:  # the trainer keeps the pairs: a restart resends them
                self._recover(err)

    def _stop_training(self) -> None:
        """Learn what waits, take the model back from the trainer process, publish its snapshot."""
        if self._starting is not None:
            self._starting.result()
            self._finish_starting()
        trainer = self._trainer
        closed = self._recovering(trainer.close)
        if self.gave_up:
            return
        self._trainer = None
        self._account(trainer)
        self.model = closed.model if isinstance(closed, _CheckpointedModel) else closed
        if trainer.unlearned[0].shape[0]:
            self._pending.append(trainer.unlearned)
        self._publish(self.model.snapshot())

    def _poll(self) -> None:
        """Publish the trainer's newest snapshot, if new (raises TrainerError if the process failed), and
        the last one again when a subscriber has joined since the last poll."""
        self._republish_to_new_subscribers()
        if self._starting is not None and self._starting.done():
            self._finish_starting()
        if self._trainer is None:
            return
        trainer = self._trainer
        snapshot = self._recovering(trainer.snapshot)
        if self.gave_up:
            return
        self._account(trainer)
        if snapshot is not self._published:
            self._publish(snapshot)

    def _recovering(self, call):
        """``call()`` (a method of the trainer), restarting the trainer and calling again after each
        fault while restarts remain; None once the trainer has given up."""
        while not self.gave_up:
            try:
                return call()
            except TrainerError as err:
                self._recover(err)
        return None

    def _recover(self, error: TrainerError) -> None:
        """After the trainer process died: restart it with every pair not yet learned while
        ``max_restarts`` allows (:class:`~solar_gp.teleop.trainers.Restarts`), else give up."""
        try:
            self._restarts.recover(self._trainer, error, self._on_fault)
        except TrainerError:
            self._give_up()
            return
        self.publish_status()

    def _on_fault(self, error: TrainerError, restarting: bool) -> None:
        """Count and log a fault of the trainer process, before it is restarted or given up on."""
        trainer = self._trainer
        self._account(trainer)
        self.counts["trainer_faults"] += 1
        self.last_fault = str(error).splitlines()[0]
        waiting = trainer.pending()[0].shape[0]
        limit = self.settings.max_restarts
        if restarting:
            self.counts["trainer_restarts"] += 1
            self.counts["resent_pairs"] += waiting
            self.get_logger().error(
                f"trainer fault: {self.last_fault}; restarting it from its last good model (restart "
                f"{self.counts['trainer_restarts']} of {limit}) with {waiting} pair(s) not yet learned"
            )
        else:
            self.get_logger().error(
                f"trainer fault: {self.last_fault}; no restart left (max_restarts {limit}): learning stops, "
                f"{waiting} pair(s) stay unlearned; the last snapshot stays published"
            )

    def _give_up(self) -> None:
        """Stop learning for good: the trainer process ends, the pairs waiting stay unlearned."""
        trainer = self._trainer
        waiting = trainer.pending()[0].shape[0]
        trainer.terminate()
        self._trainer = None
        self.gave_up = True
        self.counts["unlearned_pairs"] += waiting + sum(X.shape[0] for X, _ in self._pending)
        self._pending.clear()
        self.publish_status()

    def _account(self, trainer: Trainer) -> None:
        for report in trainer.reports[self._reports_seen :]:
            if report.failed:
                self.counts["failed_updates"] += 1
                self.get_logger().warning(
                    f"an update of {report.num_pairs} pair(s) failed ({report.message}); they are kept"
                )
            else:
                self.counts["updates"] += 1
                self.counts["updated_pairs"] += report.num_pairs
        self._reports_seen = len(trainer.reports)

    def _republish_to_new_subscribers(self) -> None:
        """Publish the last snapshot again if the snapshot topic has more subscribers than at the last poll.

        The topic is transient local, so a subscriber that joins later is sent the last snapshot by the
        middleware; a predictor that did not get it that way (seen once in a full test run: a restarted
        trainer's first snapshot never reached the running predictor) gets it live here.
        """
        subscribers = self._snapshot_publisher.get_subscription_count()
        if subscribers > self._snapshot_subscribers and self._published is not None:
            self._publish(self._published)
        self._snapshot_subscribers = subscribers

    def _publish(self, snapshot) -> None:
        self._snapshot_publisher.publish(snapshot_message(snapshot))
        self._published = snapshot
        self.num_published += 1

    def _babble(self) -> None:
        """Command one pose jittered about the first measured pose (until the model is initialised)."""
        if self._babble_center is None or self.model is not None or not self.learning:
            return
        s = self.settings
        q = self.robot.jitter(self._babble_center, 1, s.init_jitter_degrees, self._rng)[0]
        q = np.clip(q, s.joint_limits[:, 0], s.joint_limits[:, 1])
        self._command_publisher.publish(
            joint_state_message(s.joint_names, q, self.get_clock().now().nanoseconds)
        )

    def _stop_babbling(self) -> None:
        if self._babble_timer is not None:
            self._babble_timer.cancel()

    def _check_parameters(self, parameters) -> SetParametersResult:
        fixed = [p.name for p in parameters if p.name != "learning"]
        if fixed:
            return SetParametersResult(
                successful=False, reason=f"{fixed} are read at start; only 'learning' changes at run time"
            )
        if self.gave_up and any(p.value for p in parameters):
            return SetParametersResult(
                successful=False,
                reason=f"the trainer gave up after {self.counts['trainer_faults']} fault(s) "
                f"({self.last_fault}); restart the node (with checkpoint_path set, it resumes from the last "
                "checkpoint)",
            )
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters) -> None:
        for parameter in parameters:
            if parameter.name == "learning" and parameter.value != self.learning:
                self.learning = parameter.value
                self.get_logger().info("learning resumed" if self.learning else "learning paused")
                if self.learning and self.model is not None and self._starting is None:
                    self._start_trainer()
                elif not self.learning and (self._trainer is not None or self._starting is not None):
                    self._stop_training()
        self.publish_status()

    def publish_status(self) -> None:
        """Publish the trainer's status: learning or not, pairs, updates, snapshots published."""
        faults = self.counts["trainer_faults"]
        if self.gave_up:
            level = ERROR
            text = (
                f"gave up: the trainer died {faults} time(s), more than max_restarts "
                f"{self.settings.max_restarts} allows ({self.last_fault}); learning stopped, the last "
                "snapshot stays published"
            )
        elif self.model is None:
            level = WARN
            text = f"no model yet: {len(self._init_pairs)} of {self.settings.num_init} initial pairs"
        else:
            level, text = OK, "learning" if self.learning else "paused"
            if faults:
                level = WARN
                restarts = self.counts["trainer_restarts"]
                text += f"; the trainer was restarted {restarts} time(s) ({self.last_fault})"
        values = {
            "learning": self.learning,
            "gave_up": self.gave_up,
            "has_model": self.model is not None,
            "num_models": 0 if self._published is None else self._published.num_models,
            "initial_pairs": len(self._init_pairs),
            **self.counts,
            "waiting_pairs": sum(X.shape[0] for X, _ in self._pending)
            + (0 if self._trainer is None else self._trainer.pending()[0].shape[0]),
            "trainer_pid": "" if self._trainer is None else self._trainer.pid,
            "last_fault": self.last_fault,
            "unpaired": self._pairer.num_unpaired,
            "snapshots_published": self.num_published,
            **self.drops.values(),
        }
        self._status_publisher.publish(status_message(self.get_name(), level, text, values))

    def destroy_node(self) -> None:
        """Stop the trainer process (the checkpoint holds the model of the last update), then the node."""
        if self._starting is not None:
            self._starting.result()[1].terminate()
        if self._trainer is not None:
            self._trainer.terminate()
            self._trainer = None
        self._background.shutdown()
        super().destroy_node()


class _CheckpointedModel:
    """A model that saves itself after every successful update (in the trainer process, off the node;
    the file is replaced atomically, so a crash leaves the previous checkpoint whole).

    :param model: an initialised model with ``save``.
    :param path: where the checkpoint goes.
    """

    def __init__(self, model, path: str) -> None:
        self.model = model
        self.path = path

    def update(self, X, Y) -> None:
        self.model.update(X, Y)
        self.model.save(self.path)

    def predict(self, X):
        return self.model.predict(X)

    def snapshot(self):
        return self.model.snapshot()

    @property
    def is_initialized(self) -> bool:
        return self.model.is_initialized

    @property
    def num_models(self) -> int:
        return self.model.num_models

    @property
    def input_dim(self) -> int:
        return self.model.input_dim

    @property
    def output_dim(self) -> int:
        return self.model.output_dim
