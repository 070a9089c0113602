"""solar_gp.experiment.config: YAML into validated dataclasses, with errors that name the key."""

import re
from dataclasses import dataclass

import pytest

from solar_gp.experiment.config import (
    TeleopConfig,
    from_mapping,
    load_config,
    parse_assignments,
    parse_grid,
    to_mapping,
)


@dataclass(frozen=True)
class Inner:
    rate: float = 0.5
    names: tuple[str, ...] = ("a",)


@dataclass(frozen=True)
class Outer:
    count: int = 3
    inner: Inner = Inner()
    label: str | None = None
    params: dict = None


def test_defaults_nesting_and_coercion():
    config = from_mapping(Outer, {"count": 4, "inner": {"rate": 2, "names": ["x", "y"]}, "label": None})
    assert config == Outer(count=4, inner=Inner(rate=2.0, names=("x", "y")), label=None)
    assert isinstance(config.inner.rate, float)
    assert from_mapping(Outer, None) == Outer()
    assert to_mapping(config)["inner"]["names"] == ("x", "y")


@pytest.mark.parametrize(
    "mapping, message",
    [
        ({"cuont": 1}, r"unknown key\(s\) \['cuont'\] in Outer"),
        ({"count": "three"}, "count must be of type int"),
        ({"count": True}, "count must be of type int"),
        ({"inner": {"rate": "fast"}}, "inner.rate must be of type float"),
        ({"inner": {"names": "abc"}}, "inner.names must be a list"),
        ({"inner": 5}, "inner must be a mapping"),
    ],
)
def test_errors_name_the_key(mapping, message):
    with pytest.raises(ValueError, match=message):
        from_mapping(Outer, mapping)


def test_load_config_errors(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_config(TeleopConfig, tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot: {kind: [unclosed\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_config(TeleopConfig, bad)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("robot: {kind: hexapod}\n")
    with pytest.raises(ValueError, match="robot.kind must be one of"):
        load_config(TeleopConfig, wrong)


def test_command_line_assignments_are_read_as_yaml():
    assert parse_assignments(["max_iters=50", "weighting=nearest", "top_k=null", "w_gen= 0.9"]) == {
        "max_iters": 50,
        "weighting": "nearest",
        "top_k": None,
        "w_gen": 0.9,
    }
    assert parse_grid(["w_gen=0.8,0.98", "weighting=nearest"]) == {
        "w_gen": [0.8, 0.98],
        "weighting": ["nearest"],
    }


@pytest.mark.parametrize(
    "items, message",
    [
        (["max_iters"], "expected KEY=VALUE, got 'max_iters'"),
        (["=3"], "expected KEY=VALUE"),
        (["a=1", "a=2"], "'a' is given twice"),
        (["a=[1"], "the value of 'a' is not valid YAML"),
    ],
)
def test_bad_assignments_name_the_item(items, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        parse_assignments(items)
    with pytest.raises(ValueError, match=re.escape(message)):
        parse_grid(items)


def test_grid_rejects_an_empty_value():
    with pytest.raises(ValueError, match="empty value in w_gen="):
        parse_grid(["w_gen=0.8,,0.9"])
