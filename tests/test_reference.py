"""The committed reference pages (docs/reference/*.md) are what docs/generate_reference.py
writes from the code now, and they cover every schema field, command-line flag and public name."""

from __future__ import annotations

import argparse
import importlib.util
from types import ModuleType

import pytest
from conftest import REPO

REFERENCE = REPO / "docs" / "reference"
REGENERATE = "python docs/generate_reference.py"
pytestmark = pytest.mark.xdist_group("reference")  # one worker writes the pages (`written`)


@pytest.fixture(scope="module")
def generator() -> ModuleType:
    """docs/generate_reference.py as a module (docs/ is not a package)."""
    spec = importlib.util.spec_from_file_location(
        "coopik_generate_reference", REPO / "docs" / "generate_reference.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def written(generator, tmp_path_factory) -> dict[str, str]:
    """The pages the generator writes now, by file name (written once: 5 s of CPU)."""
    pages = generator.write_reference(tmp_path_factory.mktemp("reference"))
    return {p.name: p.read_text(encoding="utf-8") for p in pages}


def test_committed_reference_pages_are_current(written):
    assert set(written) == {"scenario.md", "cli.md", "api.md"}
    stale = [
        name
        for name, text in written.items()
        if not (REFERENCE / name).is_file()
        or (REFERENCE / name).read_text(encoding="utf-8") != text
    ]
    assert not stale, (
        f"docs/reference/{', '.join(stale)} stale: the code changed since they were written. "
        f"Regenerate them with `{REGENERATE}` (from the repository root) and commit the result."
    )


def test_generation_is_deterministic(generator, written, tmp_path):
    again = {p.name: p.read_text(encoding="utf-8") for p in generator.write_reference(tmp_path)}
    assert again == written


def test_scenario_reference_has_every_field_with_its_path(generator):
    from coopik import schema

    text = (REFERENCE / "scenario.md").read_text()
    for model, used_at in generator.hook.schema_models().items():
        assert f'<a id="{model.__name__.lower()}"></a>' in text, model.__name__
        for name in model.model_fields:
            assert f"| `{name}` |" in text, (model.__name__, name)
            if len(used_at) == 1:
                assert f"`{used_at[0]}.{name}`" in text, (model.__name__, name)
    # a field with a unit in its description shows it in the Unit column, not in the meaning
    assert "| `dt` | `dt` | `float` (> 0) | **required** | s | The control period. |" in text
    assert "Unit:" not in text
    assert schema.ScenarioSpec.__name__ in text


def test_cli_reference_has_every_subcommand_and_flag(generator):
    from coopik.cli import build_parser

    text = (REFERENCE / "cli.md").read_text()
    commands = generator._subcommands(build_parser())
    assert {"run", "replay", "bench", "sim", "sweep", "inspect", "solvers"} <= set(commands)
    for name, parser in commands.items():
        assert f"## `coopik {name}`" in text
        for action in parser._actions:
            if action.help == argparse.SUPPRESS:
                continue
            for flag in action.option_strings:
                assert f"`{flag}`" in text, (name, flag)


def test_api_reference_has_every_public_name(generator):
    import coopik

    text = (REFERENCE / "api.md").read_text()
    for name in coopik.__all__:
        assert f"### `coopik.{name}`" in text, name
    for package in generator.public_subpackages():
        for name in generator.public_names(package):
            assert f"### `{package.__name__}.{name}`" in text, (package.__name__, name)
    assert "coopik.solvers" in {p.__name__ for p in generator.public_subpackages()}
    assert " at 0x" not in text
