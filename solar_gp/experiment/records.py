"""``RunRecord``: the typed, versioned record of one (case, model, seed) run, as the result store keeps it.

A record is written as one JSON object at ``<store>/<case>/<model>_seed<k>.json`` and validated when it
is read: a file that is not valid JSON, not an object, of another schema version, missing a field, with
a field of the wrong type, or stored under another run's name is refused with a ``ValueError`` naming
the file (see docs/results.md).
"""

from __future__ import annotations

import dataclasses
import json
import numbers
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..teleop import TeleopResult
from .config import from_mapping, to_mapping
from .runner import ModelConfig, TeleopConfig

SCHEMA_VERSION = 1
"""The version of the record schema this package writes and reads."""


@dataclass(frozen=True)
class RunRecord:
    """One run of a case with one model and one seed: what it measured and the configs it ran with.

    :param case: the case's name.
    :param model: the model's label in tables.
    :param seed: the run's seed.
    :param summary: :meth:`~solar_gp.teleop.TeleopResult.summary`, metric name -> value (NaN where a
        metric does not apply).
    :param pass_rmse: [P] RMSE of each pass [m], the frozen pass last.
    :param errors: [T] tracking error of each step [m].
    :param update_steps: [U] the step after which each update ran.
    :param update_seconds: [U] the duration of each update [s].
    :param new_model_steps: the steps whose update opened a local model.
    :param last_pass_targets: [S, d] commanded positions of the last pass.
    :param last_pass_reached: [S, d] positions reached in the last pass.
    :param inducing_inputs: at the end of the run, the inducing inputs [M_k, d] of each local model.
    :param config: the case's config.
    :param model_config: the config of the model that ran (the case's own or a baseline).
    :param schema_version: :data:`SCHEMA_VERSION`.
    """

    case: str
    model: str
    seed: int
    summary: dict[str, float]
    pass_rmse: tuple[float, ...]
    errors: tuple[float, ...]
    update_steps: tuple[int, ...]
    update_seconds: tuple[float, ...]
    new_model_steps: tuple[int, ...]
    last_pass_targets: tuple[tuple[float, ...], ...]
    last_pass_reached: tuple[tuple[float, ...], ...]
    inducing_inputs: tuple[tuple[tuple[float, ...], ...], ...]
    config: TeleopConfig
    model_config: ModelConfig
    schema_version: int = SCHEMA_VERSION

    def __post_init__(self):
        if self.schema_version != SCHEMA_VERSION:
            raise ValueError(f"schema_version must be {SCHEMA_VERSION}, got {self.schema_version!r}")
        for name, value in self.summary.items():
            if not isinstance(name, str) or isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"summary[{name!r}] must be a number, got {value!r}")
        if not self.pass_rmse:
            raise ValueError("pass_rmse is empty: a run has at least one pass")
        if len(self.update_steps) != len(self.update_seconds):
            raise ValueError("update_steps and update_seconds must have one entry per update")
        if len(self.last_pass_targets) != len(self.last_pass_reached):
            raise ValueError("last_pass_targets and last_pass_reached must have one row per step")

    @classmethod
    def from_result(
        cls, config: TeleopConfig, model_config: ModelConfig, seed: int, result: TeleopResult
    ) -> RunRecord:
        """The record of ``result``, a run of ``config`` with ``model_config`` and ``seed``."""
        last = result.pass_index == result.pass_index.max()
        return cls(
            case=config.name,
            model=model_config.name,
            seed=int(seed),
            summary=result.summary(),
            pass_rmse=tuple(result.pass_rmse.tolist()),
            errors=tuple(result.errors.tolist()),
            update_steps=tuple(result.update_steps.tolist()),
            update_seconds=tuple(result.update_seconds.tolist()),
            new_model_steps=tuple(result.new_model_steps.tolist()),
            last_pass_targets=tuple(map(tuple, result.targets[last].tolist())),
            last_pass_reached=tuple(map(tuple, result.reached[last].tolist())),
            inducing_inputs=tuple(tuple(map(tuple, Z.tolist())) for Z in result.inducing_inputs),
            config=config,
            model_config=model_config,
        )

    @property
    def relative_path(self) -> Path:
        """Where the record lives inside a result store."""
        return record_path(self.case, self.model, self.seed)

    @property
    def training_rmse(self) -> float:
        """RMSE of the tracking error [m] over all the training passes together (NaN without one)."""
        steps = self.config.loop.num_train_passes * len(self.last_pass_targets)
        errors = np.asarray(self.errors[:steps])
        return float(np.sqrt(np.mean(errors**2))) if errors.size else float("nan")

    def metrics(self) -> dict[str, float]:
        """:attr:`summary` and the figures derived from the traces: ``training_rmse``."""
        return {**self.summary, "training_rmse": self.training_rmse}

    @property
    def is_own_model(self) -> bool:
        """Whether the run used the case's own model (not one of its baselines)."""
        own = self.config.model
        return (self.model_config.kind, self.model_config.params) == (own.kind, own.params)

    def configs(self) -> dict:
        """The case and model configs in their JSON form (what decides whether a stored run is current)."""
        return configs_json(self.config, self.model_config)

    def to_json(self) -> str:
        """The record as the JSON text of its file."""
        return json.dumps(dataclasses.asdict(self), indent=1)

    @classmethod
    def from_json(cls, text: str, *, source: str = "record") -> RunRecord:
        """The record of the JSON ``text``, validated.

        :param source: what to name in errors (the file).
        :raises ValueError: naming ``source`` and what is wrong.
        """
        try:
            mapping = json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"{source}: not valid JSON (empty or truncated?): {err}") from None
        if not isinstance(mapping, dict):
            raise ValueError(f"{source}: a run record is a JSON object, got a JSON {type(mapping).__name__}")
        version = mapping.get("schema_version")
        if version != SCHEMA_VERSION:
            raise ValueError(
                f"{source}: schema version {version!r}, this package reads run records of version "
                f"{SCHEMA_VERSION}"
            )
        required = [f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING]
        missing = [name for name in required if name not in mapping]
        if missing:
            raise ValueError(f"{source}: not a complete run record, missing {missing}")
        try:
            return from_mapping(cls, mapping, where="record")
        except ValueError as err:
            raise ValueError(f"{source}: {err}") from None

    @classmethod
    def read(cls, path: str | Path) -> RunRecord:
        """The record stored at ``path`` (``<store>/<case>/<model>_seed<k>.json``), validated.

        :raises ValueError: naming the file, when it cannot be read, is not a valid record, or holds
            the record of another run than its name says.
        """
        path = Path(path)
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as err:
            raise ValueError(f"{path}: cannot be read: {err}") from None
        record = cls.from_json(text, source=str(path))
        if path.parts[-2:] != record.relative_path.parts:
            raise ValueError(
                f"{path}: holds the record of case {record.case!r}, model {record.model!r}, seed "
                f"{record.seed}, which belongs at {record.relative_path}"
            )
        return record

    def write(self, path: str | Path) -> None:
        """Write the record to ``path`` atomically (an interrupted write leaves no partial file)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".partial")
        partial.write_text(self.to_json())
        partial.replace(path)


def record_path(case: str, model: str, seed: int) -> Path:
    """``<case>/<model>_seed<k>.json``: where the record of a run lives inside a result store, the
    names as :func:`file_stem` spells them (``SGPR refit`` -> ``sgpr_refit``)."""
    return Path(file_stem(case)) / f"{file_stem(model)}_seed{seed}.json"


def file_stem(name: str) -> str:
    """``name`` as a file name no shell treats specially: lower case, every run of characters other
    than letters, digits, ``.``, ``-`` and ``_`` one ``_`` (``"solar[w_gen=0.8]"`` -> ``"solar_w_gen_0.8"``).

    :raises ValueError: if nothing of ``name`` is left.
    """
    stem = re.sub(r"[^a-z0-9._-]+", "_", str(name).lower()).strip("_")
    if not stem.strip("."):
        raise ValueError(f"{name!r} leaves no file name")
    return stem


def configs_json(config: TeleopConfig, model_config: ModelConfig) -> dict:
    """The case and model configs as plain JSON data, for comparing a stored run with a planned one."""
    return json.loads(json.dumps({"config": to_mapping(config), "model_config": to_mapping(model_config)}))
