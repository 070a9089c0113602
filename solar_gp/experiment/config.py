"""YAML configurations turned into validated, frozen dataclasses at the edge of the library.

The classes :class:`TeleopConfig` (with :class:`RobotConfig`, :class:`TrajectoryConfig`,
:class:`ModelConfig`, :class:`LoopConfig` and :class:`PaperFigures`) are the schema of the case files
in ``configs/`` (docs/cli.md describes every key). A config class is a frozen dataclass whose fields
have defaults; :func:`from_mapping` builds one from a mapping (nested dataclasses from nested
mappings), and :func:`load_config` from a YAML file. Every problem is a :class:`ConfigError` (a
``ValueError``) naming the key, and, for a file, the file and line: unknown keys (with the nearest
valid one suggested), values of the wrong type (with the type expected), model and trajectory
parameters their function does not take.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import types
import typing
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml

from .. import baselines
from ..local import SolarGP
from ..robots.trajectories import TRAJECTORIES

C = TypeVar("C")

MODELS = {
    "solar": SolarGP,
    "streaming_sgp": baselines.StreamingSparseGP,
    "batch_sgpr": baselines.BatchSGPR,
    "exact_gp": baselines.ExactGP,
    "local_gpr": baselines.LocalGPR,
}
"""Model kinds a config may name, and the class each builds."""


class ConfigError(ValueError):
    """A config that cannot be used, located by its key path and, when read from a file, file and line.

    :param template: what is wrong; ``{key}`` in it stands for the dotted key path (``model.params.w_gen``).
    :param path: the key path inside the config, e.g. ``("model", "params", "w_gen")``.
    :param file: the config file, if read from one.
    :param line: the 1-based line of the key in ``file``.
    """

    def __init__(self, template: str, *, path: tuple = (), file: Path | None = None, line: int | None = None):
        self.template, self.path, self.file, self.line = template, tuple(path), file, line
        super().__init__(str(self))

    @property
    def message(self) -> str:
        """What is wrong, with the key path filled in (no file or line)."""
        return self.template.replace(KEY, _dotted(self.path))

    def __str__(self) -> str:
        if self.file is None:
            return self.message
        where = str(self.file) if self.line is None else f"{self.file}, line {self.line}"
        return f"{where}: {self.message}"

    def located(
        self, *, prefix: tuple = (), file: Path | None = None, line: int | None = None
    ) -> ConfigError:
        """The same problem under the key path ``prefix``, in ``file`` at ``line``."""
        return ConfigError(self.template, path=prefix + self.path, file=file, line=line)


KEY = "{key}"
"""The placeholder of the key path in a :class:`ConfigError` template."""


def from_mapping(cls: type[C], mapping: dict[str, Any] | None, *, where: str = "") -> C:
    """An instance of the dataclass ``cls`` from ``mapping``; missing keys take their defaults.

    :param cls: a dataclass type.
    :param mapping: keys and values, as read from YAML.
    :param where: the key path of ``mapping`` inside the file (dotted), for error messages.
    :raises ConfigError: naming the key of an unknown key or a value of the wrong type.
    """
    prefix = tuple(where.split(".")) if where else ()
    return _from_mapping(cls, mapping, prefix)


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
    """Read the YAML file at ``path`` into the config class ``cls``.

    :raises ConfigError: for a missing, unreadable, empty or invalid file, naming the file, and the line
        and key where the problem is.
    """
    path = Path(path)
    if path.is_dir():
        example = next(iter(sorted(path.glob("*.yaml"))), path / "case.yaml")
        raise ConfigError(f"{path} is a directory: give a case file, e.g. {example}")
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file {path} does not exist") from None
    except OSError as err:
        raise ConfigError(f"config file {path} cannot be read: {err.strerror}") from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        mapping = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        problem = getattr(err, "problem", None) or str(err)
        raise ConfigError(f"not valid YAML: {problem}", file=path, line=line) from None
    if mapping is None:
        raise ConfigError("the config file is empty: give at least the case's name", file=path)
    try:
        return _from_mapping(cls, mapping, ())
    except ConfigError as err:
        lines = _key_lines(node)
        line = next(
            (lines[err.path[:n]] for n in range(len(err.path), -1, -1) if err.path[:n] in lines), None
        )
        raise err.located(file=path, line=line) from None


def _from_mapping(cls, mapping, prefix: tuple):
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, dict):
        raise ConfigError(
            f"{KEY if prefix else cls.__name__} must be a mapping, got {type(mapping).__name__}", path=prefix
        )
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [key for key in mapping if key not in fields]
    if unknown:
        raise ConfigError(
            f"unknown key(s) {unknown} in {_dotted(prefix) or cls.__name__}"
            f"{_suggestion(unknown[0], fields)}; valid keys: {sorted(fields)}",
            path=prefix + (unknown[0],),
        )
    hints = typing.get_type_hints(cls)
    values = {name: _coerce(hints[name], value, prefix + (name,)) for name, value in mapping.items()}
    try:
        return cls(**values)
    except ConfigError as err:
        raise err.located(prefix=prefix) from None


def _coerce(hint, value, path: tuple):
    """``value`` checked against the type ``hint`` (int may stand for float; lists become tuples)."""
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        return _from_mapping(hint, value, path)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in (o for o in options if o is not type(None)):
            try:
                return _coerce(option, value, path)
            except ConfigError as err:
                errors.append(err)
        raise errors[0]
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{KEY} must be a list, got {value!r}", path=path)
        args = typing.get_args(hint)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        if item is None and len(args) != len(value):
            raise ConfigError(f"{KEY} must have {len(args)} entries, got {len(value)}", path=path)
        return tuple(_coerce(item or args[i], v, path + (i,)) for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{KEY} must be a mapping, got {value!r}", path=path)
        return dict(value)
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            raise ConfigError(f"{KEY} must be one of {typing.get_args(hint)}, got {value!r}", path=path)
        return value
    if hint is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if hint is Any or (
        isinstance(hint, type) and isinstance(value, hint) and not (hint is int and isinstance(value, bool))
    ):
        return value
    name = getattr(hint, "__name__", str(hint))
    raise ConfigError(f"{KEY} must be of type {name}{_type_words(hint)}, got {value!r}", path=path)


_TYPE_WORDS = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}
"""How error messages name the simple types a config value may need."""


def _type_words(hint) -> str:
    return f" ({_TYPE_WORDS[hint]})" if hint in _TYPE_WORDS else ""


def _check_arguments(
    function: Callable,
    arguments: dict[str, Any],
    path: tuple,
    *,
    what: str,
    set_by_config: Iterable[str] = (),
) -> None:
    """Check the keyword ``arguments`` for ``function``: names it takes (any, for a function with
    ``**kwargs``, which passes them on and checks them itself), types its annotations state.

    Only simple annotations (``int``, ``float``, ``str``, ``bool``, optionally ``| None``) are checked;
    the function still validates values.

    :param what: how the message names ``function``, e.g. ``"model 'solar' (SolarGP)"``.
    :param set_by_config: parameters the config sets itself, which ``arguments`` may not give.
    """
    signature = inspect.signature(function)
    takes = {
        name
        for name, parameter in signature.parameters.items()
        if parameter.kind in (parameter.POSITIONAL_OR_KEYWORD, parameter.KEYWORD_ONLY)
    } - set(set_by_config)
    open_ended = any(parameter.kind == parameter.VAR_KEYWORD for parameter in signature.parameters.values())
    for name in arguments:
        if name not in takes and not open_ended:
            raise ConfigError(
                f"{KEY}: {what} got an unexpected keyword argument {name!r}"
                f"{_suggestion(name, takes)}; it takes {sorted(takes)}",
                path=path + (name,),
            )
    hints = typing.get_type_hints(function.__init__ if inspect.isclass(function) else function)
    for name, value in arguments.items():
        hint = hints.get(name)
        simple = [h for h in typing.get_args(hint) or (hint,) if h is not type(None)]
        if len(simple) == 1 and simple[0] in _TYPE_WORDS:
            _coerce(hint, value, path + (name,))


def _unknown(what: str, name: str, valid: Iterable[str]) -> str:
    return f"unknown {what} {name!r}{_suggestion(name, valid)}; valid: {sorted(valid)}"


def _suggestion(name, valid: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the valid name closest to ``name``, or nothing."""
    close = difflib.get_close_matches(str(name), list(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _dotted(path: tuple) -> str:
    """``("trajectory", "center_offset", 0)`` as ``"trajectory.center_offset[0]"``."""
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text


def _key_lines(node, path: tuple = ()) -> dict[tuple, int]:
    """The 1-based line of every key path of a composed YAML document (of each item of a list)."""
    lines: dict[tuple, int] = {}
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            lines[path + (key.value,)] = key.start_mark.line + 1
            lines.update(_key_lines(value, path + (key.value,)))
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[path + (i,)] = item.start_mark.line + 1
            lines.update(_key_lines(item, path + (i,)))
    return lines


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

    ``center_offset`` is the path center minus the start pose's end-effector position; ``params`` are
    the shape's own arguments (radius, width, height, turns, normal, rotation, ...), checked against
    the shape function's signature.
    """

    shape: str = "pentagon"
    num_points: int = 100
    center_offset: tuple[float, ...] = (-0.2, 0.0)
    params: dict[str, Any] = field(default_factory=lambda: {"radius": 0.2})

    def __post_init__(self):
        function = TRAJECTORIES.get(self.shape)
        if function is None:
            raise ConfigError(
                f"{KEY}: {_unknown('trajectory shape', self.shape, TRAJECTORIES)}", path=("shape",)
            )
        _check_arguments(
            function,
            self.params,
            ("params",),
            what=f"trajectory {self.shape!r}",
            set_by_config=("center", "num_points"),
        )


@dataclass(frozen=True)
class ModelConfig:
    """A streaming regressor: ``kind`` names a class of :data:`MODELS`, ``params`` its keyword arguments
    (checked against the class's signature: names, and types where the signature gives a simple one)."""

    kind: str = "solar"
    params: dict[str, Any] = field(
        default_factory=lambda: {"num_inducing": 25}
    )  # as configs/table1/pentagon.yaml
    label: str | None = None
    seeds: tuple[int, ...] | None = None  # None: the case's seeds

    def __post_init__(self):
        model_class = MODELS.get(self.kind)
        if model_class is None:
            raise ConfigError(f"{KEY}: {_unknown('model kind', self.kind, MODELS)}", path=("kind",))
        _check_arguments(
            model_class, self.params, ("params",), what=f"model {self.kind!r} ({model_class.__name__})"
        )

    @property
    def name(self) -> str:
        """How tables name this model."""
        return self.label or self.kind


@dataclass(frozen=True)
class LoopConfig:
    """Keyword arguments of :func:`solar_gp.teleop.run_teleop`, or of the parallel runtime.

    ``rate_hz`` None runs the sequential loop (an update every ``train_every`` steps); a rate runs
    :func:`solar_gp.teleop.run_parallel_teleop` at that command rate, its trainer learning at least
    ``train_every`` pairs per update (``use_snapshot`` must then be True). ``position_noise`` [m] and
    ``joint_noise_degrees`` [deg] are the standard deviations of the Gaussian sensor noise on the
    recorded pairs (finite, >= 0). With a rate, ``max_batch`` (pairs) and ``update_budget`` (seconds)
    bound what one update may cost (:class:`solar_gp.teleop.UpdateBudget`; None: no bound) and
    ``max_restarts`` is how many times a trainer that dies is restarted.
    """

    num_init: int = 30
    init_jitter_degrees: float = 5.0
    train_every: int = 10
    num_train_passes: int = 3
    frozen_pass: bool = True
    lowpass_coefficient: float | None = None
    use_snapshot: bool = True
    rate_hz: float | None = None
    position_noise: float = 0.0
    joint_noise_degrees: float = 0.0
    max_batch: int | None = None
    update_budget: float | None = None
    max_restarts: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "joint_noise_degrees"):
            value = getattr(self, name)
            number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not number or not 0 <= value < float("inf"):
                raise ValueError(f"loop.{name} must be finite and non-negative, got {value!r}")
        for name, minimum in (("max_batch", 1), ("max_restarts", 0)):
            value = getattr(self, name)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int) or value < minimum
            ):
                raise ValueError(f"loop.{name} must be an integer >= {minimum}, got {value!r}")
        budget = self.update_budget
        if budget is not None and (isinstance(budget, bool) or not 0 < budget < float("inf")):
            raise ValueError(
                f"loop.update_budget must be a positive number of seconds or null, got {budget!r}"
            )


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
            raise ConfigError(f"empty value in {key}={text!r}")
        grid[key] = [_yaml_value(key, value) for value in values]
    return grid


def _split_assignments(items: Sequence[str]) -> list[tuple[str, str]]:
    """``[(key, text), ...]`` of ``KEY=TEXT`` items, keys stripped, non-empty and distinct."""
    pairs: list[tuple[str, str]] = []
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"expected KEY=VALUE, got {item!r}")
        if key in dict(pairs):
            raise ConfigError(f"{key!r} is given twice")
        pairs.append((key, text))
    return pairs


def _yaml_value(key: str, text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ConfigError(f"the value of {key!r} is not valid YAML: {err}") from None
