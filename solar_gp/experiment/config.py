"""YAML configurations turned into validated, frozen dataclasses at the edge of the library.

The classes :class:`TeleopConfig` (with :class:`RobotConfig`, :class:`TrajectoryConfig`,
:class:`ModelConfig`, :class:`LoopConfig` and :class:`PaperFigures`) are the schema of the case files
in ``configs/``. A config class is a frozen dataclass whose fields have defaults; :func:`from_mapping`
builds one from a mapping (nested dataclasses from nested mappings), rejecting unknown keys and values
of the wrong type with a ``ValueError`` that names the key.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml

C = TypeVar("C")


@dataclass(frozen=True)
class RobotConfig:
    """The simulated arm: ``planar`` (link_lengths), ``spatial`` (num_links, reach) or ``baxter``."""

    kind: Literal["planar", "spatial", "baxter"] = "planar"
    link_lengths: tuple[float, ...] = (0.4, 0.35, 0.25)
    num_links: int = 3
    reach: float = 1.0
    active_joints: tuple[str, ...] = ("s0", "s1", "e1", "w1")


@dataclass(frozen=True)
class TrajectoryConfig:
    """The commanded path: a shape of :mod:`solar_gp.robots.trajectories` placed relative to FK(q0).

    ``centre_offset`` is the path centre minus the start pose's end-effector position; ``params`` are
    the shape's own arguments (radius, width, height, turns, normal, rotation, ...).
    """

    shape: str = "pentagon"
    num_points: int = 100
    centre_offset: tuple[float, ...] = (-0.2, 0.0)
    params: dict[str, Any] = field(default_factory=lambda: {"radius": 0.2})


@dataclass(frozen=True)
class ModelConfig:
    """A streaming regressor: ``kind`` names a class of :data:`solar_gp.experiment.runner.MODELS`, ``params``
    its keyword arguments."""

    kind: str = "solar"
    params: dict[str, Any] = field(
        default_factory=lambda: {
            "num_inducing": 25,
            "w_gen": 0.98,
            "weighting": "local_precision",
            "max_iters": 10,
        }
    )  # as configs/table1/pentagon.yaml
    label: str | None = None
    seeds: tuple[int, ...] | None = None  # None: the case's seeds

    @property
    def name(self) -> str:
        """How tables name this model."""
        return self.label or self.kind


@dataclass(frozen=True)
class LoopConfig:
    """Keyword arguments of :func:`solar_gp.teleop.run_teleop`, or of the parallel runtime.

    ``rate_hz`` None runs the sequential loop (an update every ``train_every`` steps); a rate runs
    :func:`solar_gp.teleop.run_parallel_teleop` at that command rate, its trainer learning at least
    ``train_every`` pairs per update (``use_snapshot`` must then be True).
    """

    num_init: int = 30
    init_jitter_degrees: float = 5.0
    train_every: int = 10
    num_train_passes: int = 3
    frozen_pass: bool = True
    lowpass_coefficient: float | None = None
    use_snapshot: bool = True
    rate_hz: float | None = None


@dataclass(frozen=True)
class PaperFigures:
    """What the paper reports for a case (Table I), printed beside ours."""

    rmse: float | None = None
    num_models: int | None = None
    num_inducing: int | None = None


@dataclass(frozen=True)
class TeleopConfig:
    """One sequential teleoperation case; the defaults are the built-in default job (a planar pentagon)."""

    name: str = "pentagon"
    robot: RobotConfig = RobotConfig()
    q0: tuple[float, ...] = (0.3, 0.9, 0.9)
    trajectory: TrajectoryConfig = TrajectoryConfig()
    model: ModelConfig = ModelConfig()
    loop: LoopConfig = LoopConfig()
    seeds: tuple[int, ...] = (0, 1, 2)
    baselines: tuple[ModelConfig, ...] = ()
    paper: PaperFigures = PaperFigures()


def from_mapping(cls: type[C], mapping: dict[str, Any] | None, *, where: str = "") -> C:
    """An instance of the dataclass ``cls`` from ``mapping``; missing keys take their defaults.

    :param cls: a dataclass type.
    :param mapping: keys and values, as read from YAML.
    :param where: the key path of ``mapping`` inside the file, for error messages.
    """
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, dict):
        raise ValueError(f"{where or cls.__name__} must be a mapping, got {type(mapping).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(mapping) - set(fields))
    if unknown:
        raise ValueError(f"unknown key(s) {unknown} in {where or cls.__name__}; valid keys: {sorted(fields)}")
    hints = typing.get_type_hints(cls)
    values = {
        name: _coerce(hints[name], value, f"{where}.{name}" if where else name)
        for name, value in mapping.items()
    }
    return cls(**values)


def to_mapping(config) -> dict[str, Any]:
    """The plain-data form of a config dataclass (for writing beside results)."""
    return dataclasses.asdict(config)


def case_files(directory: str | Path) -> dict[str, Path]:
    """The case files ``<name>.yaml`` of ``directory`` (e.g. ``configs/table1``), by name, sorted.

    :raises ValueError: if ``directory`` holds no ``.yaml`` file.
    """
    paths = sorted(Path(directory).glob("*.yaml"))
    if not paths:
        raise ValueError(f"no case file (*.yaml) in {str(directory)!r}")
    return {path.stem: path for path in paths}


def load_config(cls: type[C], path: str | Path) -> C:
    """Read the YAML file at ``path`` into the config class ``cls``."""
    path = Path(path)
    try:
        mapping = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"config file {path} does not exist") from None
    except yaml.YAMLError as err:
        raise ValueError(f"config file {path} is not valid YAML: {err}") from None
    return from_mapping(cls, mapping, where=path.name)


def _coerce(hint, value, where: str):
    """``value`` checked against the type ``hint`` (int may stand for float; lists become tuples)."""
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        return from_mapping(hint, value, where=where)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in (o for o in options if o is not type(None)):
            try:
                return _coerce(option, value, where)
            except ValueError as err:
                errors.append(str(err))
        raise ValueError(errors[0])
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where} must be a list, got {value!r}")
        args = typing.get_args(hint)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        if item is None and len(args) != len(value):
            raise ValueError(f"{where} must have {len(args)} entries, got {len(value)}")
        return tuple(_coerce(item or args[i], v, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise ValueError(f"{where} must be a mapping, got {value!r}")
        return dict(value)
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            raise ValueError(f"{where} must be one of {typing.get_args(hint)}, got {value!r}")
        return value
    if hint is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if hint is Any or (
        isinstance(hint, type) and isinstance(value, hint) and not (hint is int and isinstance(value, bool))
    ):
        return value
    name = getattr(hint, "__name__", str(hint))
    raise ValueError(f"{where} must be of type {name}, got {value!r}")


def parse_assignments(items: Sequence[str]) -> dict[str, Any]:
    """Command-line ``KEY=VALUE`` items as ``{key: value}``, each value read as YAML (``0.8`` -> 0.8).

    :raises ValueError: naming an item without ``=``, with an empty key, repeated, or not valid YAML.
    """
    return {key: _yaml_value(key, text) for key, text in _split_assignments(items)}


def parse_grid(items: Sequence[str]) -> dict[str, list[Any]]:
    """Command-line ``KEY=V1,V2,...`` items as ``{key: [v1, v2, ...]}``, each value read as YAML.

    :raises ValueError: as :func:`parse_assignments`, and for an empty value in the list.
    """
    grid = {}
    for key, text in _split_assignments(items):
        values = text.split(",")
        if any(not value.strip() for value in values):
            raise ValueError(f"empty value in {key}={text!r}")
        grid[key] = [_yaml_value(key, value) for value in values]
    return grid


def _split_assignments(items: Sequence[str]) -> list[tuple[str, str]]:
    """``[(key, text), ...]`` of ``KEY=TEXT`` items, keys stripped, non-empty and distinct."""
    pairs: list[tuple[str, str]] = []
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"expected KEY=VALUE, got {item!r}")
        if key in dict(pairs):
            raise ValueError(f"{key!r} is given twice")
        pairs.append((key, text))
    return pairs


def _yaml_value(key: str, text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f"the value of {key!r} is not valid YAML: {err}") from None
