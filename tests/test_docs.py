"""The documentation: ``mkdocs build --strict`` succeeds, every Python example in it runs, every code
object and repository path it names exists.

Each ```python block of README.md and docs/*.md is executed; the blocks of one file run in order in
one namespace, as a reader would type them, so an example that drifts from the code fails here. Each
backticked dotted name ``solar_gp.…`` is imported (its module) and looked up (the rest), each
backticked repository path is looked for on disk, and each equation section of docs/maths.md names the
code that implements it.
"""

import argparse
import dataclasses
import functools
import importlib
import inspect
import pkgutil
import re
import subprocess
import sys
import typing
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import solar_gp
from solar_gp import cli
from solar_gp.experiment.config import TeleopConfig

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```$", re.MULTILINE | re.DOTALL)
FENCED_BLOCK = re.compile(r"^```.*?^```$", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"`([^`\n]+)`")
DOTTED_NAME = re.compile(r"(?<![\w./])solar_gp(?:\.\w+)+")
# Directories of the repository whose paths the pages name; results/ is written by runs, not kept.
REPOSITORY_DIRS = ("solar_gp", "configs", "scripts", "experiments", "tests", "docs")
CLASS_ATTRIBUTE = re.compile(r"(?<![\w.])([A-Z]\w*)\.(\w+)")
LOCAL_VARIABLES = re.compile(
    r"local variables?\s+((?:`\w+`(?:,\s+|\s+and\s+)?)+)\s*of\s+`(solar_gp(?:\.\w+)+)`"
)


def python_blocks(path: Path) -> list[tuple[int, str]]:
    """``(line, code)`` of every ```python block of the Markdown file ``path``."""
    text = path.read_text()
    return [(text.count("\n", 0, match.start()) + 2, match.group(1)) for match in PYTHON_BLOCK.finditer(text)]


def code_spans(path: Path) -> list[tuple[int, str]]:
    """``(line, text)`` of every inline code span of the Markdown file ``path`` outside fenced blocks."""
    text = FENCED_BLOCK.sub(lambda block: "\n" * block.group(0).count("\n"), path.read_text())
    return [(text.count("\n", 0, match.start()) + 1, match.group(1)) for match in CODE_SPAN.finditer(text)]


def resolve(name: str):
    """The object the dotted name ``solar_gp.…`` names: its longest importable module, then attributes
    (None for a field without a default, which is no class attribute).

    :raises LookupError: naming the part that does not exist.
    """
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        module_name = ".".join(parts[:n])
        try:
            obj = importlib.import_module(module_name)
        except ModuleNotFoundError as err:
            if not f"{module_name}.".startswith(f"{err.name}."):
                raise  # a missing dependency, not a missing part of the name
            continue
        for depth, attribute in enumerate(parts[n:], n + 1):
            if hasattr(obj, attribute):
                obj = getattr(obj, attribute)
            elif inspect.isclass(obj) and has_attribute(obj, attribute):
                obj = None  # a field without a default
            else:
                raise LookupError(f"{'.'.join(parts[: depth - 1])} has no attribute {attribute!r}")
        return obj
    raise LookupError(f"no module {parts[0]!r}")


def repository_paths(span: str) -> list[str]:
    """The repository paths in the code span ``span`` (a path alone, or among a command's words).

    A path starts with one of ``REPOSITORY_DIRS``; under ``solar_gp/`` it must name a file (an
    extension) or a directory (a trailing ``/``), since ``solar_gp/<name>`` is also a ROS topic name.
    A bare file name ``name.py`` counts too. ``<case>`` and ``*`` are placeholders.
    """
    paths = []
    for word in span.split():
        word = re.sub(r":\d+$", "", word)
        top, slash, rest = word.partition("/")
        if top in REPOSITORY_DIRS and slash:
            if top != "solar_gp" or word.endswith("/") or re.search(r"\.\w+$", rest):
                paths.append(word)
        elif re.fullmatch(r"\w+\.py", word):
            paths.append(word)
    return paths


def path_exists(path: str) -> bool:
    """Whether the repository path (a glob with ``<...>`` or ``*``) names something that exists;
    a bare ``name.py`` may sit in any directory of the repository."""
    pattern = re.sub(r"<[^>]+>", "*", path)
    if "/" not in pattern:
        return any(any((ROOT / top).rglob(pattern)) for top in REPOSITORY_DIRS)
    return any(ROOT.glob(pattern.rstrip("/")))


@functools.cache
def package_classes() -> dict[str, list[type]]:
    """The classes defined in the modules of ``solar_gp``, by name."""
    classes: dict[str, list[type]] = {}
    for info in pkgutil.walk_packages(solar_gp.__path__, "solar_gp."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if inspect.isclass(obj) and obj.__module__ == info.name:
                classes.setdefault(name, []).append(obj)
    return classes


def has_attribute(cls: type, name: str) -> bool:
    """Whether ``cls`` has the attribute, counting dataclass and NamedTuple fields."""
    fields = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    return hasattr(cls, name) or name in fields or name in getattr(cls, "_fields", ())


@pytest.mark.parametrize("page", PAGES, ids=lambda path: path.relative_to(ROOT).as_posix())
def test_every_named_code_object_exists(page):
    missing = []
    for line, span in code_spans(page):
        for name in DOTTED_NAME.findall(span):
            try:
                resolve(name)
            except LookupError as err:
                missing.append(f"{page.name}:{line}: `{name}`: {err}")
        for class_name, attribute in CLASS_ATTRIBUTE.findall(span):
            classes = package_classes().get(class_name, [])
            if classes and not any(has_attribute(cls, attribute) for cls in classes):
                missing.append(f"{page.name}:{line}: `{class_name}.{attribute}`: no such attribute")
    assert not missing, "\n".join(missing)


@pytest.mark.parametrize("page", PAGES, ids=lambda path: path.relative_to(ROOT).as_posix())
def test_every_named_repository_path_exists(page):
    missing = [
        f"{page.name}:{line}: {path}"
        for line, span in code_spans(page)
        for path in repository_paths(span)
        if not path_exists(path)
    ]
    assert not missing, "\n".join(missing)


def test_every_local_variable_named_in_the_maths_is_one_of_its_function():
    text = (ROOT / "docs" / "maths.md").read_text()
    claims = LOCAL_VARIABLES.findall(text)
    assert claims, "docs/maths.md names the local variables of the bound's code"
    for names, function in claims:
        code = inspect.unwrap(resolve(function)).__code__
        unknown = [name for name in re.findall(r"`(\w+)`", names) if name not in code.co_varnames]
        assert not unknown, f"{function} has no local variables {unknown}"


def maths_sections() -> list[tuple[str, str]]:
    """``(heading, text)`` of each ``##`` section of docs/maths.md."""
    parts = re.split(r"^## (.+)$", (ROOT / "docs" / "maths.md").read_text(), flags=re.MULTILINE)
    return list(zip(parts[1::2], parts[2::2]))


def test_each_equation_section_of_the_maths_names_the_code_that_implements_it():
    sections = [(heading, text) for heading, text in maths_sections() if re.search(r"^    \S", text, re.M)]
    assert len(sections) >= 5, [heading for heading, _ in sections]
    for heading, text in sections:
        names = [name for span in CODE_SPAN.findall(text) for name in DOTTED_NAME.findall(span)]
        implementations = [name for name in names if callable(resolve(name))]
        assert implementations, f"docs/maths.md, section {heading!r}: name the function or class (solar_gp.…)"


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


SETTING_DEFAULTS_IN_WORDS = {"kernel": "`RBF(d, ARD=True)`", "base_inducing": "`num_inducing`"}


def test_the_usage_page_gives_every_solar_gp_setting_with_its_default():
    page = (ROOT / "docs" / "usage.md").read_text()
    rows = {}
    for line in page.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`"):
            names = cells[0].split(", ")
            for name, default in zip(names, cells[1].split(", ", len(names) - 1)):
                rows[name.strip("`")] = default
    for name, parameter in inspect.signature(solar_gp.SolarGP).parameters.items():
        assert name in rows, f"docs/usage.md's settings table has no row for {name}"
        default = parameter.default
        words = SETTING_DEFAULTS_IN_WORDS.get(
            name, f'`"{default}"`' if isinstance(default, str) else str(default)
        )
        assert rows[name] == words, (
            f"docs/usage.md gives {name} the default {rows[name]}, SolarGP has {words}"
        )


def test_center_has_one_spelling_in_the_package_its_configs_and_docs():
    files = [*PAGES, *(ROOT / "solar_gp").rglob("*.py"), *(ROOT / "configs").rglob("*.yaml")]
    british = re.compile(r"centre", re.IGNORECASE)
    found = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in files
        for line, text in enumerate(path.read_text().splitlines(), 1)
        if british.search(text)
    ]
    assert len(files) > 50 and not found, f"spell it center, as the code does: {found}"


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
