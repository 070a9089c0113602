"""The documentation: ``mkdocs build --strict`` succeeds, and every Python example in it runs.

Each ```python block of README.md and docs/*.md is executed; the blocks of one file run in order in
one namespace, as a reader would type them, so an example that drifts from the code fails here.
"""

import argparse
import dataclasses
import re
import subprocess
import sys
import typing
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from solar_gp import cli
from solar_gp.experiment.config import TeleopConfig

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```$", re.MULTILINE | re.DOTALL)


def python_blocks(path: Path) -> list[tuple[int, str]]:
    """``(line, code)`` of every ```python block of the Markdown file ``path``."""
    text = path.read_text()
    return [(text.count("\n", 0, match.start()) + 2, match.group(1)) for match in PYTHON_BLOCK.finditer(text)]


def test_the_site_builds_without_a_warning(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert "WARNING" not in result.stderr, result.stderr
    assert (tmp_path / "site" / "api" / "local" / "index.html").exists()


def test_the_pages_have_python_examples():
    assert python_blocks(ROOT / "README.md") and python_blocks(ROOT / "docs" / "usage.md")


@pytest.mark.parametrize("page", PAGES, ids=lambda path: path.relative_to(ROOT).as_posix())
def test_every_python_example_runs(page, tmp_path, monkeypatch):
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    np.random.seed(0)
    namespace = {"__name__": "__docs__"}
    for line, code in python_blocks(page):
        exec(compile(code, f"{page.name}:{line}", "exec"), namespace)


def option_strings(parser) -> set[str]:
    """Every option and positional name of ``parser`` and of its subcommands, recursively."""
    names = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for command in action.choices.values():
                names |= option_strings(command)
        elif not isinstance(action, argparse._HelpAction):
            names |= set(action.option_strings) or {action.dest.upper()}
    return names


def test_the_command_line_page_lists_every_option():
    page = (ROOT / "docs" / "cli.md").read_text()
    missing = sorted(name for name in option_strings(cli.build_parser()) if f"`{name}" not in page)
    assert not missing, f"docs/cli.md does not describe {missing}"


def config_keys(cls, prefix: str = "") -> list[str]:
    """The dotted keys of the config dataclass ``cls``, nested dataclasses expanded."""
    keys = []
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[field.name]):
            keys += config_keys(hints[field.name], f"{prefix}{field.name}.")
        else:
            keys.append(f"{prefix}{field.name}")
    return keys


def test_the_command_line_page_lists_every_case_file_key():
    page = (ROOT / "docs" / "cli.md").read_text()
    missing = [key for key in config_keys(TeleopConfig) if f"`{key}`" not in page]
    assert not missing, f"docs/cli.md does not describe the case-file keys {missing}"


def test_the_readme_is_a_front_page_whose_links_exist():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) < 200
    assert "pip install -e . && solar-gp" in text and 'pip install -e ".[test]" && python -m pytest' in text
    links = re.findall(r"\]\((docs/[^)#]+)", text)
    assert links and all((ROOT / link).is_file() for link in links), links


def test_the_config_error_shown_in_the_readme_is_what_the_command_prints(tmp_path, capsys, monkeypatch):
    star = (ROOT / "configs" / "table1" / "star.yaml").read_text()
    wrong = star.replace("num_inducing: 25}", "num_inducing: 25, w_gen: high}")
    assert wrong != star, "the example needs star.yaml's model line"
    (tmp_path / "star.yaml").write_text(wrong)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit):
        cli.main(["run", "--config", "star.yaml"])
    printed = capsys.readouterr().err.strip()
    assert printed in (ROOT / "README.md").read_text() and printed in (ROOT / "docs" / "cli.md").read_text()
