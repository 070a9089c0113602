"""The file format of trained models: ``OSGPR``, ``SolarGP`` and ``PredictorSnapshot`` (docs/file-format.md).

A file is a NumPy ``.npz`` archive (a zip of ``.npy`` arrays) that loads with ``allow_pickle=False``:
one entry ``metadata`` holds a JSON document (the format's name and version, the package version, the
kind of object, every setting, the GPy kernels and likelihoods as GPy's own ``to_dict`` dictionaries
with their constraints, the random generator's state, and the dtype, shape and SHA-256 of every other
entry); every other entry is a float64 or int64 array. Loading never runs code from the file: no
pickle, and GPy classes are instantiated only from :data:`ALLOWED_GPY_CLASSES`. A file that is
truncated, corrupted, of another version or kind, or whose arrays do not match their checksums is
refused with a ``ValueError`` naming the file and the fault.

The classes expose this module as ``save(file)`` and the classmethod ``load(file)``; ``file`` is a
path or a binary file object (``io.BytesIO``). Saving to a path is atomic (a temporary file in the
same directory, then a rename), so a file on disk is always complete.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import logging
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any, BinaryIO

import GPy
import numpy as np
import paramz

from .gp import OSGPR, StreamingPrior, linalg
from .gp.lazy import LazyOSGPR
from .local.partition import Partition
from .local.reservoir import PairReservoir
from .local.snapshot import PredictorSnapshot, RBFKernels
from .local.solar import SolarGP, _State

logger = logging.getLogger(__name__)

FORMAT_NAME = "solar_gp model"
FORMAT_VERSION = 12
READABLE_VERSIONS = {
    "OSGPR": tuple(range(1, FORMAT_VERSION + 1)),
    "SolarGP": tuple(range(1, FORMAT_VERSION + 1)),
    "PredictorSnapshot": tuple(range(2, FORMAT_VERSION + 1)),
}
"""The format versions each kind of object is read from: version 2 changed only how a snapshot is stored
(its kernels as plain arrays), so model files of version 1 still load; snapshots of version 1 do not.
Version 3 added SolarGP settings and a state field (:data:`SOLAR_BEFORE_VERSION_3`), version 4 one more
SolarGP setting (:data:`SOLAR_BEFORE_VERSION_4`), version 5 another (:data:`SOLAR_BEFORE_VERSION_5`),
version 6 another, also a snapshot's (:data:`BEFORE_VERSION_6`), version 7 another SolarGP setting
(:data:`SOLAR_BEFORE_VERSION_7`; a snapshot holds its effect, the scaled metric, already), version 8
another (:data:`SOLAR_BEFORE_VERSION_8`), version 9 another (:data:`SOLAR_BEFORE_VERSION_9`), version 10
another and a state field, also a snapshot's (:data:`BEFORE_VERSION_10`), version 11 two more SolarGP
settings (:data:`SOLAR_BEFORE_VERSION_11`), version 12 three more and four state fields, and a
snapshot's fallback shares and offsets (:data:`BEFORE_VERSION_12`)."""

SOLAR_BEFORE_VERSION_3 = {
    "settings": {"new_model_hyperparameters": "learned", "min_new_pairs": 1, "fallback_distance": 1.0},
    "state": {"num_unassigned": 0},
}
"""What a SolarGP saved before format version 3 did without the settings and state field that version
added: a new model for any pair, its hyperparameters learned at once, the fallback at ``d_gen``, and
every pair in a local model."""

SOLAR_BEFORE_VERSION_4 = {"settings": {"new_model_noise": "base"}}
"""What a SolarGP saved before format version 4 did without the setting that version added: a new
local model started from the base model's noise variance."""

SOLAR_BEFORE_VERSION_5 = {"settings": {"restricted_radius": None}}
"""What a SolarGP saved before format version 5 did without the setting that version added: a new
model's prior restricted to the generation distance."""

BEFORE_VERSION_6 = {"weighting_variance": "predictive"}
"""What a SolarGP or a snapshot saved before format version 6 did without the setting that version
added: the mixture weighed each model by its predictive variance, noise included."""

SOLAR_BEFORE_VERSION_7 = {"settings": {"weighting_sharpness": 4.0}}
"""What a SolarGP saved before format version 7 did without the setting that version added: the
``"local_precision"`` rule's sharpness ``c`` was 4."""

SOLAR_BEFORE_VERSION_8 = {"settings": {"share_radius": None}}
"""What a SolarGP saved before format version 8 did without the setting that version added: each pair
went to one local model."""

SOLAR_BEFORE_VERSION_9 = {"settings": {"base_collapse_guard": False}}
"""What a SolarGP saved before format version 9 did without the setting that version added: every
optimum of the base model was kept."""

BEFORE_VERSION_10 = {"settings": {"center_outputs": False}, "state": ("output_offset",)}
"""What a SolarGP or a snapshot saved before format version 10 did without the setting and the state
field (an array) that version added: outputs were not centered, their offset zero."""

SOLAR_BEFORE_VERSION_11 = {"settings": {"base_growth": None, "max_base_inducing": None}}
"""What a SolarGP saved before format version 11 did without the settings that version added: the base
model kept ``base_inducing`` inducing inputs."""

BEFORE_VERSION_12 = {
    "settings": {"fallback_share": "none", "validation_pairs": 30, "fallback_evidence": False},
    "state": ("reservoir", "reservoir_rng", "fallback_shares", "log_ratio"),
}
"""What a SolarGP or a snapshot saved before format version 12 did without the settings and the state
fields that version added: the base model took no share of the local models' weights, and no pairs were
kept to score one (the state fields None)."""

SOLAR_SETTINGS_ADDED = (
    (3, SOLAR_BEFORE_VERSION_3["settings"]),
    (4, SOLAR_BEFORE_VERSION_4["settings"]),
    (5, SOLAR_BEFORE_VERSION_5["settings"]),
    (6, BEFORE_VERSION_6),
    (7, SOLAR_BEFORE_VERSION_7["settings"]),
    (8, SOLAR_BEFORE_VERSION_8["settings"]),
    (9, SOLAR_BEFORE_VERSION_9["settings"]),
    (10, BEFORE_VERSION_10["settings"]),
    (11, SOLAR_BEFORE_VERSION_11["settings"]),
    (12, BEFORE_VERSION_12["settings"]),
)
"""The format version that added each group of SolarGP settings, and the values a file saved before it
loads with (what the model did then)."""

METADATA = "metadata"
"""The archive entry holding the JSON metadata."""

ALLOWED_GPY_CLASSES = frozenset(
    {
        "GPy.kern.RBF",
        "GPy.kern.Matern32",
        "GPy.kern.Matern52",
        "GPy.kern.Exponential",
        "GPy.kern.RatQuad",
        "GPy.kern.Linear",
        "GPy.kern.Bias",
        "GPy.kern.White",
        "GPy.kern.StdPeriodic",
        "GPy.kern.Add",
        "GPy.kern.Prod",
        "GPy.likelihoods.Gaussian",
        "GPy.likelihoods.link_functions.Identity",
    }
)
"""The GPy classes a file may name (GPy's ``from_dict`` instantiates the class a dictionary names)."""

_TRANSFORMS = {
    cls.__name__: cls
    for cls in (
        paramz.transformations.Logexp,
        paramz.transformations.Exponent,
        paramz.transformations.NegativeLogexp,
        paramz.transformations.NegativeExponent,
        paramz.transformations.Square,
    )
}
"""Parameter transformations without arguments; ``Logistic`` (bounds) and fixes are handled apart."""

_ARRAY_DTYPES = ("<f8", "<i8")
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "SFC64")
"""Bit generators whose state is plain JSON (integers); ``np.random.default_rng`` uses PCG64."""

KINDS = {"OSGPR": OSGPR, "SolarGP": SolarGP, "PredictorSnapshot": PredictorSnapshot}
"""The kinds of object a file can hold."""


# ---------------------------------------------------------------------------------------- entry points


def save(obj: OSGPR | SolarGP | PredictorSnapshot, file: str | os.PathLike | BinaryIO) -> None:
    """Write ``obj`` to ``file`` (a path, written atomically, or a binary file object).

    :raises ValueError: if ``obj`` holds something the format cannot represent (a GPy class outside
        :data:`ALLOWED_GPY_CLASSES`, parameter priors, a setting of an unknown type); nothing is written.
    """
    kind = _kind_of(type(obj))
    writer = _Writer()
    body = _ENCODERS[kind](obj, writer)
    metadata = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "package_version": _package_version(),
        "kind": kind,
        "jitter": linalg.get_jitter(),
        kind: body,
        "arrays": {name: _describe(array) for name, array in writer.arrays.items()},
    }
    writer.arrays[METADATA] = np.array(json.dumps(metadata, allow_nan=False))
    if isinstance(file, (str, os.PathLike)):
        _write_atomically(Path(file), writer.arrays)
    else:
        np.savez(file, **writer.arrays)


def load(file: str | os.PathLike | BinaryIO, expected: type) -> Any:
    """Read an object of class ``expected`` (``OSGPR``, ``SolarGP`` or ``PredictorSnapshot``) from ``file``.

    :raises ValueError: naming the file, if it is not a complete, intact file of this format and
        version holding an object of that kind.
    """
    source = _name_of(file)
    kind = _kind_of(expected)
    reader = _Reader.open(file, source)
    found = reader.metadata.get("kind")
    if found != kind:
        raise ValueError(f"{source}: the file holds {found!r}, not {kind!r}")
    version = reader.metadata["format_version"]
    if version not in READABLE_VERSIONS[kind]:
        raise ValueError(
            f"{source}: a {kind} of format version {version}, which this package (solar_gp "
            f"{_package_version()}) reads only from version {READABLE_VERSIONS[kind][0]} on; save it again "
            "from its model"
        )
    try:
        with linalg.single_threaded_blas():
            return _DECODERS[kind](_field(reader.metadata, kind, dict), reader)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, np.linalg.LinAlgError) as err:
        raise ValueError(f"{source}: invalid {kind} in the file: {err}") from None


def _kind_of(cls: type) -> str:
    for kind, base in KINDS.items():
        if issubclass(cls, base):
            return kind
    raise ValueError(f"cannot save or load {cls.__name__}: the file format holds {sorted(KINDS)}")


def _package_version() -> str:
    from . import __version__

    return __version__


def _name_of(file) -> str:
    if isinstance(file, (str, os.PathLike)):
        return str(file)
    name = getattr(file, "name", None)
    return str(name) if isinstance(name, str) else f"<{type(file).__name__}>"


def _write_atomically(path: Path, arrays: dict[str, np.ndarray]) -> None:
    descriptor, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    try:
        with os.fdopen(descriptor, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(partial, path)
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise


# ---------------------------------------------------------------------------------------- the container


def _describe(array: np.ndarray) -> dict:
    return {"dtype": array.dtype.str, "shape": list(array.shape), "sha256": _digest(array)}


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


class _Writer:
    """Collects the arrays of a file under unique names."""

    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}

    def add(self, name: str, array, dtype=float) -> str:
        array = np.array(array, dtype=dtype)
        if array.dtype.str not in _ARRAY_DTYPES:
            raise ValueError(f"array {name!r} has dtype {array.dtype}, not float64 or int64")
        if name in self.arrays or name == METADATA:
            raise ValueError(f"array name {name!r} is used twice")
        self.arrays[name] = array
        return name


class _Reader:
    """The verified contents of a file: its metadata and its arrays, each checked against its checksum."""

    def __init__(self, source: str, metadata: dict, arrays: dict[str, np.ndarray]):
        self.source, self.metadata, self.arrays = source, metadata, arrays

    @classmethod
    def open(cls, file, source: str) -> _Reader:
        try:
            archive = np.load(file, allow_pickle=False)
        except (FileNotFoundError, IsADirectoryError, PermissionError) as err:
            raise ValueError(f"{source}: cannot be read ({err})") from None
        except (zipfile.BadZipFile, EOFError, OSError) as err:
            raise ValueError(f"{source}: truncated or corrupted file ({err})") from None
        except ValueError as err:  # neither .npz nor .npy: a pickle, text, ...
            raise ValueError(f"{source}: not a {FORMAT_NAME} file ({err})") from None
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise ValueError(f"{source}: not a {FORMAT_NAME} file (a single .npy array, not .npz)")
        with archive:
            if METADATA not in archive.files:
                raise ValueError(f"{source}: not a {FORMAT_NAME} file (no {METADATA!r} entry)")
            try:
                contents = {name: archive[name] for name in archive.files}
            except (zipfile.BadZipFile, EOFError, OSError, KeyError) as err:
                raise ValueError(f"{source}: truncated or corrupted file ({err})") from None
            except ValueError as err:  # an object array: pickled data
                raise ValueError(f"{source}: not a {FORMAT_NAME} file ({err})") from None
        metadata = cls._metadata(contents.pop(METADATA), source)
        described = _field(metadata, "arrays", dict, source)
        if set(described) != set(contents):
            missing, extra = sorted(set(described) - set(contents)), sorted(set(contents) - set(described))
            raise ValueError(f"{source}: arrays do not match the metadata (missing {missing}, extra {extra})")
        for name, array in contents.items():
            expected = described[name]
            if not isinstance(expected, dict) or expected.get("dtype") not in _ARRAY_DTYPES:
                raise ValueError(f"{source}: array {name!r} has no valid description in the metadata")
            if array.dtype.str != expected["dtype"] or list(array.shape) != expected.get("shape"):
                raise ValueError(
                    f"{source}: array {name!r} is {array.dtype.str} {list(array.shape)}, the metadata says "
                    f"{expected['dtype']} {expected.get('shape')}"
                )
            if _digest(array) != expected.get("sha256"):
                raise ValueError(f"{source}: array {name!r} does not match its SHA-256 checksum")
            array.flags.writeable = False
        return cls(source, metadata, contents)

    @staticmethod
    def _metadata(entry: np.ndarray, source: str) -> dict:
        if entry.dtype.kind != "U" or entry.shape != ():
            raise ValueError(f"{source}: the {METADATA!r} entry is not a JSON text")
        try:
            metadata = json.loads(str(entry[()]))
        except json.JSONDecodeError as err:
            raise ValueError(f"{source}: the metadata is not valid JSON ({err})") from None
        if not isinstance(metadata, dict) or metadata.get("format") != FORMAT_NAME:
            raise ValueError(f"{source}: not a {FORMAT_NAME} file")
        version = metadata.get("format_version")
        readable = sorted({v for versions in READABLE_VERSIONS.values() for v in versions})
        if isinstance(version, bool) or version not in readable:
            raise ValueError(
                f"{source}: format version {version!r}; this package (solar_gp {_package_version()}) "
                f"reads versions {readable[0]} to {readable[-1]}"
            )
        jitter = metadata.get("jitter")
        if jitter != linalg.get_jitter():
            logger.warning(
                "%s was saved with jitter %r, the current jitter is %r: predictions may differ",
                source,
                jitter,
                linalg.get_jitter(),
            )
        return metadata

    def array(self, name: str, ndim: int | None = None) -> np.ndarray:
        if not isinstance(name, str) or name not in self.arrays:
            raise ValueError(f"array {name!r} is not in the file")
        array = self.arrays[name]
        if ndim is not None and array.ndim != ndim:
            raise ValueError(f"array {name!r} must be {ndim}-D, got shape {array.shape}")
        return array


def _field(mapping: dict, key: str, kind: type | tuple[type, ...], source: str = "metadata"):
    """``mapping[key]``, checked to be of ``kind``."""
    if not isinstance(mapping, dict) or key not in mapping:
        raise ValueError(f"{source}: missing {key!r}")
    value = mapping[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        raise ValueError(f"{source}: {key!r} has the wrong type ({type(value).__name__})")
    return value


# ---------------------------------------------------------------------------------------- GPy objects


def _encode_gpy(obj, writer: _Writer | None, name: str = "") -> dict:
    """A GPy kernel or likelihood: GPy's ``to_dict``, and (given a ``writer``) its constraints and its
    parameter values (an array); a model's parts leave their parameters to the model's."""
    structure = obj.to_dict()
    _check_classes(structure)
    return {"gpy": structure, **(_encode_parameters(obj, writer, name) if writer is not None else {})}


def _decode_gpy(meta: dict, reader: _Reader | None, base: type):
    """The GPy object of :func:`_encode_gpy`; its saved parameters set when a ``reader`` is given."""
    structure = _field(meta, "gpy", dict)
    _check_classes(structure)
    obj = base.from_dict(structure)
    if not isinstance(obj, base):
        raise ValueError(f"{structure.get('class')} is not a {base.__name__}")
    if reader is not None:
        _decode_parameters(obj, meta, reader)
    return obj


def _check_classes(structure) -> None:
    """Refuse a GPy dictionary naming, anywhere inside, a class outside :data:`ALLOWED_GPY_CLASSES`."""
    if isinstance(structure, dict):
        if "class" in structure and structure["class"] not in ALLOWED_GPY_CLASSES:
            raise ValueError(f"GPy class {structure['class']!r} is not among the classes a file may hold")
        for value in structure.values():
            _check_classes(value)
    elif isinstance(structure, list):
        for value in structure:
            _check_classes(value)


def _encode_parameters(obj, writer: _Writer, name: str) -> dict:
    """The values (``param_array``) and the constraints, per parameter, of a paramz object."""
    if obj.priors.size:
        raise ValueError(f"{obj.name}: parameter priors cannot be saved in the file format")
    constraints = []
    for index, parameter in enumerate(obj.flattened_parameters):
        for transform, indices in parameter.constraints.items():
            constraints.append(
                {
                    "parameter": index,
                    "name": parameter.name,
                    **_encode_transform(transform),
                    "indices": indices.tolist(),
                }
            )
    return {"values": writer.add(f"{name}.values", obj.param_array), "constraints": constraints}


def _decode_parameters(obj, meta: dict, reader: _Reader) -> None:
    """Constrain ``obj`` as saved and set its values (which triggers one update of a model)."""
    values = reader.array(_field(meta, "values", str), ndim=1)
    if values.shape != obj.param_array.shape:
        raise ValueError(f"{obj.name} has {obj.param_array.size} parameters, the file {values.size}")
    parameters = obj.flattened_parameters
    obj.unconstrain()
    for constraint in _field(meta, "constraints", list):
        index = _field(constraint, "parameter", int)
        if not 0 <= index < len(parameters) or parameters[index].name != constraint.get("name"):
            raise ValueError(f"constraint on an unknown parameter {constraint.get('name')!r}")
        indices = np.array(_field(constraint, "indices", list), dtype=np.int64)
        if indices.size == 0 or indices.min() < 0 or indices.max() >= parameters[index].size:
            raise ValueError(f"constraint indices {indices.tolist()} out of range for {constraint['name']!r}")
        view = parameters[index][indices]
        transform = _decode_transform(constraint)
        if transform is None:
            view.fix(warning=False)
        else:
            view.constrain(transform, warning=False)
    obj[:] = values


def _encode_transform(transform) -> dict:
    if transform is paramz.transformations.__fixed__:
        return {"transform": "fixed"}
    if type(transform) is paramz.transformations.Logistic:
        return {"transform": "Logistic", "lower": transform.lower, "upper": transform.upper}
    if type(transform).__name__ in _TRANSFORMS and type(transform) is _TRANSFORMS[type(transform).__name__]:
        return {"transform": type(transform).__name__}
    raise ValueError(f"parameter transformation {transform} cannot be saved in the file format")


def _decode_transform(meta: dict):
    """The paramz transformation of ``meta``, None for a fixed parameter."""
    name = _field(meta, "transform", str)
    if name == "fixed":
        return None
    if name == "Logistic":
        return paramz.transformations.Logistic(
            _field(meta, "lower", (int, float)), _field(meta, "upper", (int, float))
        )
    if name not in _TRANSFORMS:
        raise ValueError(f"unknown parameter transformation {name!r}")
    return _TRANSFORMS[name]()


# ---------------------------------------------------------------------------------------- OSGPR


def _encode_osgpr(model: OSGPR, writer: _Writer, name: str = "osgpr") -> dict:
    meta = {
        "name": model.name,
        "kernel": _encode_gpy(model.kern, None),
        "likelihood": _encode_gpy(model.likelihood, None),
        "model": _encode_parameters(model, writer, name),
        "X": writer.add(f"{name}.X", model.X),
        "Y": writer.add(f"{name}.Y", model.Y),
        "Z": writer.add(f"{name}.Z", model.Z.values),
        "prior": None,
    }
    if model.prior is not None:
        meta["prior"] = {
            key: writer.add(f"{name}.prior.{key}", getattr(model.prior, key))
            for key in ("Z", "Kaa", "Delta", "eta")
        }
    return meta


def _decode_osgpr(meta: dict, reader: _Reader) -> OSGPR:
    prior = meta.get("prior")
    if prior is not None:
        prior = StreamingPrior(
            **{key: reader.array(_field(prior, key, str), ndim=2) for key in ("Z", "Kaa", "Delta", "eta")}
        )
    model = OSGPR(
        np.array(reader.array(_field(meta, "X", str), ndim=2)),
        np.array(reader.array(_field(meta, "Y", str), ndim=2)),
        _decode_gpy(_field(meta, "kernel", dict), None, GPy.kern.Kern),
        reader.array(_field(meta, "Z", str), ndim=2),
        prior=prior,
        likelihood=_decode_gpy(_field(meta, "likelihood", dict), None, GPy.likelihoods.Likelihood),
        name=_field(meta, "name", str),
    )
    _decode_parameters(model, _field(meta, "model", dict), reader)
    return model


# ---------------------------------------------------------------------------------------- SolarGP


def _encode_solar(model: SolarGP, writer: _Writer) -> dict:
    settings = {
        name: _encode_value(getattr(model, name), writer, f"settings.{name}")
        for name in _settings_of(SolarGP)
    }
    state = None
    if model._state is not None:
        state = {
            field.name: _encode_value(
                _built(getattr(model._state, field.name)), writer, f"state.{field.name}"
            )
            for field in dataclasses.fields(_State)
        }
    return {"settings": settings, "state": state}


def _decode_solar(meta: dict, reader: _Reader) -> SolarGP:
    settings = _field(meta, "settings", dict)
    state = meta.get("state")
    version = reader.metadata["format_version"]
    for added_in, before in SOLAR_SETTINGS_ADDED:
        if version < added_in:
            settings = _as_json_values(before) | settings
    if version < 3 and isinstance(state, dict):
        state = _as_json_values(SOLAR_BEFORE_VERSION_3["state"]) | state
    expected = _settings_of(SolarGP)
    unknown = sorted(set(settings) - set(expected))
    if unknown:
        raise ValueError(f"unknown setting(s) {unknown}; SolarGP takes {expected}")
    model = SolarGP(**{name: _decode_value(value, reader) for name, value in settings.items()})
    if state is None:
        return model
    names = [field.name for field in dataclasses.fields(_State)]
    if not isinstance(state, dict):
        raise ValueError(f"the state must hold exactly the fields {names}")
    missing = [
        name
        for added_in, fields in ((10, BEFORE_VERSION_10["state"]), (12, BEFORE_VERSION_12["state"]))
        if version < added_in
        for name in fields
        if name not in state
    ]
    if set(state) | set(missing) != set(names):
        raise ValueError(f"the state must hold exactly the fields {names}")
    fields = {name: _decode_value(state[name], reader) for name in names if name not in missing}
    if "output_offset" in missing:
        base = fields["base"]
        fields["output_offset"] = np.zeros(base.output_dim) if isinstance(base, OSGPR) else None
    fields.update({name: None for name in BEFORE_VERSION_12["state"] if name in missing})
    _check_solar_state(fields)
    fields["base"], fields["local"] = _lazy(fields["base"]), _lazy(fields["local"])
    model._state = _State(**fields)
    return model


def _as_json_values(values: dict) -> dict:
    """Plain values as :func:`_encode_value` tags them."""
    return {name: {"type": "json", "value": value} for name, value in values.items()}


def _lazy(value):
    """A loaded state field as SolarGP holds it: its GPy models (already built) as LazyOSGPR."""
    if isinstance(value, OSGPR):
        return LazyOSGPR(value)
    if isinstance(value, tuple) and all(isinstance(item, OSGPR) for item in value):
        return tuple(LazyOSGPR(item) for item in value)
    return value


def _built(value):
    """A state field as it is saved: SolarGP's models as their GPy models (built if they were not yet)."""
    if isinstance(value, LazyOSGPR):
        return value.model
    if isinstance(value, tuple) and value and all(isinstance(item, LazyOSGPR) for item in value):
        return tuple(item.model for item in value)
    return value


def _settings_of(cls: type) -> list[str]:
    """The keyword arguments of ``cls`` (every one kept as an attribute of the same name)."""
    return [name for name in inspect.signature(cls).parameters]


def _check_solar_state(fields: dict) -> None:
    """The consistency a saved state must have: one center per local model, dimensions that agree."""
    local, partition, base = fields.get("local"), fields.get("partition"), fields.get("base")
    if isinstance(local, tuple) and isinstance(partition, Partition) and isinstance(base, OSGPR):
        if len(local) != partition.num_models or not local:
            raise ValueError(f"{len(local)} local models but {partition.num_models} centers")
        for model in (base, *local):
            if (model.input_dim, model.output_dim) != (partition.input_dim, base.output_dim):
                raise ValueError("the models' input and output dimensions do not agree")
        offset = fields.get("output_offset")
        if not (
            isinstance(offset, np.ndarray)
            and offset.shape == (base.output_dim,)
            and np.all(np.isfinite(offset))
        ):
            raise ValueError(f"the output offset must be {base.output_dim} finite numbers")
        _check_reservoir_state(fields, len(local), partition.input_dim, base.output_dim)


def _check_reservoir_state(fields: dict, num_models: int, input_dim: int, output_dim: int) -> None:
    """The kept pairs, their generator, the fallback shares and ``rbar``: all None, or the first three for
    K models (``rbar`` None until enough models are scored)."""
    reservoir, rng, shares, log_ratio = (fields.get(name) for name in BEFORE_VERSION_12["state"])
    if reservoir is None and rng is None and shares is None and log_ratio is None:
        return
    if not (
        isinstance(reservoir, PairReservoir)
        and isinstance(rng, np.random.Generator)
        and isinstance(shares, np.ndarray)
    ):
        raise ValueError("the kept pairs, their generator and the fallback shares must all be saved, or none")
    if reservoir.num_models != num_models or reservoir.inputs.shape[1] != input_dim:
        raise ValueError(f"the kept pairs must be of {num_models} models of {input_dim} inputs")
    if reservoir.outputs.shape[1] != output_dim:
        raise ValueError(f"the kept pairs must have {output_dim} outputs")
    if shares.shape != (num_models,) or not np.all((shares >= 0.0) & (shares <= 1.0)):
        raise ValueError(f"the fallback shares must be {num_models} numbers in [0, 1]")
    if not (log_ratio is None or (isinstance(log_ratio, float) and np.isfinite(log_ratio))):
        raise ValueError(f"the mean log error ratio must be a finite number or null, got {log_ratio!r}")


def _encode_value(value, writer: _Writer, name: str) -> dict:
    """One setting or state field, tagged with its type so that loading rebuilds it without guessing."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return {"type": "json", "value": value}
    if isinstance(value, np.integer | np.floating):
        return {"type": "json", "value": value.item()}
    if isinstance(value, OSGPR):
        return {"type": "OSGPR", "value": _encode_osgpr(value, writer, name)}
    if isinstance(value, tuple) and all(isinstance(item, OSGPR) for item in value):
        return {
            "type": "OSGPR tuple",
            "value": [_encode_osgpr(m, writer, f"{name}.{k}") for k, m in enumerate(value)],
        }
    if isinstance(value, Partition):
        return {
            "type": "Partition",
            "centers": writer.add(f"{name}.centers", value.centers),
            "counts": writer.add(f"{name}.counts", value.counts, dtype=np.int64),
        }
    if isinstance(value, PairReservoir):
        return {
            "type": "PairReservoir",
            "size": value.size,
            **{
                part: writer.add(f"{name}.{part}", getattr(value, part), dtype=dtype)
                for part, dtype in (
                    ("inputs", float),
                    ("outputs", float),
                    ("owners", np.int64),
                    ("seen", np.int64),
                )
            },
        }
    if isinstance(value, np.random.Generator):
        state = value.bit_generator.state
        if state["bit_generator"] not in _BIT_GENERATORS:
            raise ValueError(f"{name}: a {state['bit_generator']} generator cannot be saved")
        return {"type": "Generator", "state": state}
    if isinstance(value, np.ndarray):
        return {"type": "array", "value": writer.add(name, value, dtype=value.dtype)}
    if isinstance(value, GPy.kern.Kern):
        return {"type": "kernel", "value": _encode_gpy(value, writer, name)}
    raise ValueError(f"{name}: a {type(value).__name__} cannot be saved in the file format")


def _decode_value(meta: dict, reader: _Reader):
    kind = _field(meta, "type", str)
    if kind == "json":
        value = meta.get("value")
        if not (value is None or isinstance(value, (bool, int, float, str))):
            raise ValueError(f"a plain value must be a number, a string or null, got {value!r}")
        return value
    if kind == "OSGPR":
        return _decode_osgpr(_field(meta, "value", dict), reader)
    if kind == "OSGPR tuple":
        return tuple(_decode_osgpr(item, reader) for item in _field(meta, "value", list))
    if kind == "Partition":
        return Partition(
            reader.array(_field(meta, "centers", str), 2), reader.array(_field(meta, "counts", str), 1)
        )
    if kind == "PairReservoir":
        return PairReservoir(
            reader.array(_field(meta, "inputs", str), 2),
            reader.array(_field(meta, "outputs", str), 2),
            reader.array(_field(meta, "owners", str), 1),
            reader.array(_field(meta, "seen", str), 1),
            _field(meta, "size", int),
        )
    if kind == "Generator":
        state = _field(meta, "state", dict)
        name = state.get("bit_generator")
        if name not in _BIT_GENERATORS:
            raise ValueError(f"bit generator {name!r} is not among {_BIT_GENERATORS}")
        bit_generator = getattr(np.random, name)()
        bit_generator.state = state
        return np.random.Generator(bit_generator)
    if kind == "array":
        return np.array(reader.array(_field(meta, "value", str)))
    if kind == "kernel":
        return _decode_gpy(_field(meta, "value", dict), reader, GPy.kern.Kern)
    raise ValueError(f"unknown value type {kind!r}")


# ---------------------------------------------------------------------------------------- PredictorSnapshot


_SNAPSHOT_ARRAYS = ("centers", "W", "num_inducing", "Z", "woodbury_vector", "woodbury_inv", "noise_variance")
"""The arrays of a saved snapshot; ``Z`` and the Woodbury arrays padded to the largest model."""


def _encode_snapshot(snapshot: PredictorSnapshot, writer: _Writer) -> dict:
    state = snapshot.__getstate__()
    meta = {
        name: writer.add(
            f"snapshot.{name}", state[f"_{name}"], dtype=np.int64 if name == "num_inducing" else float
        )
        for name in _SNAPSHOT_ARRAYS
    }
    if snapshot.numpy_only:
        meta["kernel"] = {
            "type": "RBF",
            "variance": writer.add("snapshot.kernel.variance", state["_kern_variance"]),
            "lengthscale": writer.add("snapshot.kernel.lengthscale", state["_lengthscale"]),
        }
    else:
        meta["kernel"] = {
            "type": "GPy",
            "kernels": [
                _encode_gpy(kern, writer, f"snapshot.kernel.{k}") for k, kern in enumerate(state["_kernels"])
            ],
        }
    meta["output_offset"] = writer.add("snapshot.output_offset", state["_output_offset"])
    for name in ("fallback_shares", "fallback_offsets"):
        value = state[f"_{name}"]
        meta[name] = None if value is None else writer.add(f"snapshot.{name}", value)
    meta["mixture"] = {
        "weighting": snapshot.weighting,
        "top_k": snapshot.top_k,
        "weighting_variance": snapshot.weighting_variance,
        "fallback_log_proximity": state["_fallback_log_proximity"],
    }
    return meta


def _decode_snapshot(meta: dict, reader: _Reader) -> PredictorSnapshot:
    """Rebuild the snapshot through a validating constructor; an RBF snapshot builds no GPy object."""
    arrays = {name: reader.array(_field(meta, name, str)) for name in _SNAPSHOT_ARRAYS}
    sizes, Z = arrays["num_inducing"], arrays["Z"]
    if not (sizes.ndim == 1 and Z.ndim == 3 and sizes.shape[0] == Z.shape[0]):
        raise ValueError(f"num_inducing of shape {sizes.shape} does not fit Z of shape {Z.shape}")
    if not np.all((sizes >= 1) & (sizes <= Z.shape[1])):
        raise ValueError(f"num_inducing {sizes.tolist()} does not fit Z of shape {Z.shape}")
    vectors, inverses = arrays["woodbury_vector"], arrays["woodbury_inv"]
    if vectors.ndim != 3 or inverses.ndim != 3:
        raise ValueError("woodbury_vector and woodbury_inv must be 3-D")
    mixture = _field(meta, "mixture", dict)
    if reader.metadata["format_version"] < 6:
        mixture = BEFORE_VERSION_6 | mixture
    output_offset = (
        reader.array(_field(meta, "output_offset", str), 1)
        if reader.metadata["format_version"] >= 10
        else None
    )
    fallback = {
        name: reader.array(_field(meta, name, str), 1)
        if reader.metadata["format_version"] >= 12 and meta.get(name) is not None
        else None
        for name in ("fallback_shares", "fallback_offsets")
    }
    common = dict(
        centers=arrays["centers"],
        W=arrays["W"],
        Z=[z[:m] for z, m in zip(Z, sizes)],
        woodbury_vector=[v[:m] for v, m in zip(vectors, sizes)],
        woodbury_inv=[a[:m, :m] for a, m in zip(inverses, sizes)],
        noise_variance=arrays["noise_variance"],
        output_offset=output_offset,
        **fallback,
        **mixture,
    )
    kernel = _field(meta, "kernel", dict)
    kind = _field(kernel, "type", str)
    if kind == "RBF":
        variance = reader.array(_field(kernel, "variance", str), 1)
        lengthscale = reader.array(_field(kernel, "lengthscale", str), 2)
        return PredictorSnapshot(kernels=RBFKernels(variance, lengthscale), **common)
    if kind == "GPy":
        kernels = [_decode_gpy(item, reader, GPy.kern.Kern) for item in _field(kernel, "kernels", list)]
        return PredictorSnapshot(kernels=kernels, **common)
    raise ValueError(f"unknown snapshot kernel type {kind!r}; a snapshot holds 'RBF' or 'GPy' kernels")


_ENCODERS = {
    "OSGPR": lambda model, writer: _encode_osgpr(model, writer),
    "SolarGP": _encode_solar,
    "PredictorSnapshot": _encode_snapshot,
}
_DECODERS = {"OSGPR": _decode_osgpr, "SolarGP": _decode_solar, "PredictorSnapshot": _decode_snapshot}
