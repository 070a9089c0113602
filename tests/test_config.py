"""solar_gp.experiment.config: YAML into validated dataclasses, with errors that name the key."""

from dataclasses import dataclass

import pytest

from solar_gp.experiment.config import from_mapping, load_config, to_mapping
from solar_gp.experiment.runner import TeleopConfig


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
