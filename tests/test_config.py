"""solar_gp.experiment.config: YAML into validated dataclasses, with errors that name the key."""

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from solar_gp.experiment.config import (
    ConfigError,
    TeleopConfig,
    case_files,
    from_mapping,
    load_config,
    parse_assignments,
    parse_grid,
    to_mapping,
)
from solar_gp.experiment.scenarios import ScenarioConfig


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


def test_load_config_locates_each_error_by_file_line_and_key(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text("name: t\nloop:\n  num_init: 10\n  train_every: ten\n")
    with pytest.raises(ConfigError) as info:
        load_config(TeleopConfig, path)
    error = info.value
    assert (error.file, error.line, error.path) == (path, 4, ("loop", "train_every"))
    assert str(error) == f"{path}, line 4: loop.train_every must be of type int (an integer), got 'ten'"


def test_list_entries_are_located_by_their_own_line(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text("name: t\nq0:\n  - 0.3\n  - zero\n  - 0.9\n")
    with pytest.raises(ConfigError, match=r"line 4: q0\[1\] must be of type float \(a number\), got 'zero'"):
        load_config(TeleopConfig, path)


def test_unknown_keys_suggest_the_nearest_valid_one():
    with pytest.raises(
        ConfigError, match=r"unknown key\(s\) \['rate_hzz'\] in loop \(did you mean 'rate_hz'\?\)"
    ):
        from_mapping(TeleopConfig, {"loop": {"rate_hzz": 50}})
    with pytest.raises(ConfigError, match=r"unknown model kind 'sollar' \(did you mean 'solar'\?\)"):
        from_mapping(TeleopConfig, {"model": {"kind": "sollar"}})
    with pytest.raises(ConfigError, match=r"unknown trajectory shape 'hexagon'"):
        from_mapping(TeleopConfig, {"trajectory": {"shape": "hexagon"}})


@pytest.mark.parametrize(
    "case, old, new, section",
    [
        ("table1/pentagon.yaml", "centre_offset", "center_offset", "trajectory"),
        ("scenarios/scale_x1.yaml", "centre", "center", "stream"),
    ],
)
def test_an_old_british_key_is_located_and_the_american_one_suggested(tmp_path, case, old, new, section):
    text = (Path(__file__).resolve().parent.parent / "configs" / case).read_text()
    line = next(i for i, row in enumerate(text.splitlines(), 1) if row.lstrip().startswith(f"{new}:"))
    path = tmp_path / "old.yaml"
    path.write_text(text.replace(f"{new}:", f"{old}:"))
    cls = ScenarioConfig if case.startswith("scenarios/") else TeleopConfig
    with pytest.raises(ConfigError) as info:
        load_config(cls, path)
    assert (info.value.file, info.value.line) == (path, line)
    assert str(info.value).startswith(
        f"{path}, line {line}: unknown key(s) [{old!r}] in {section} (did you mean {new!r}?)"
    )


def test_model_params_are_checked_against_the_model_class():
    with pytest.raises(
        ConfigError, match=r"model.params.w_gen must be of type float \(a number\), got 'high'"
    ):
        from_mapping(TeleopConfig, {"model": {"kind": "solar", "params": {"w_gen": "high"}}})
    with pytest.raises(ConfigError, match=r"model.params.num_inducers: model 'solar' \(SolarGP\) got an "):
        from_mapping(TeleopConfig, {"model": {"params": {"num_inducers": 3}}})
    with pytest.raises(ConfigError, match=r"baselines\[0\].params.max_point: model 'exact_gp'"):
        from_mapping(TeleopConfig, {"baselines": [{"kind": "exact_gp", "params": {"max_point": 5}}]})
    config = from_mapping(
        TeleopConfig, {"model": {"kind": "local_gpr", "params": {"w_gen": 1, "num_nearest": None}}}
    )
    assert config.model.params == {"w_gen": 1, "num_nearest": None}


def test_config_errors_are_value_errors_and_empty_files_are_refused(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("\n# nothing here\n")
    with pytest.raises(ValueError, match="empty.yaml: the config file is empty"):
        load_config(TeleopConfig, empty)
    with pytest.raises(ValueError, match="is a directory: give a case file"):
        load_config(TeleopConfig, tmp_path)


def test_case_files_are_discovered_by_name(tmp_path):
    for name in ("star", "circle"):
        (tmp_path / f"{name}.yaml").write_text(f"name: {name}\n")
    assert list(case_files(tmp_path)) == ["circle", "star"]
    with pytest.raises(ValueError, match="no case file"):
        case_files(tmp_path / "nowhere")
