"""The step's modules import downwards only: no arrow runs back up (read from the source, so
imports under ``TYPE_CHECKING`` count too)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src" / "coopik"


def imported_modules(path: Path) -> set[str]:
    """Every ``coopik.*`` module `path` imports (relative imports resolved, any scope)."""
    package = ["coopik", *path.relative_to(SRC).parent.parts]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *(node.module.split(".") if node.module else [])])
            out.add(module)
            out.update(f"{module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
    return {m for m in out if m.startswith("coopik")}


def modules(*relative: str) -> list[Path]:
    """The source files of the named modules or packages (folders: every file inside)."""
    out = []
    for name in relative:
        path = SRC / name
        out.extend(sorted(path.glob("*.py")) if path.is_dir() else [path])
    return out


@pytest.mark.parametrize(
    ("readers", "forbidden"),
    [
        (("state.py",), {"assemble", "tasks", "constraints", "controller", "fast"}),
        (("tasks", "constraints.py"), {"assemble", "controller"}),
        (("outcome.py",), {"controller", "fast"}),
        (("fast",), {"controller"}),
    ],
)
def test_no_import_runs_back_up(readers: tuple[str, ...], forbidden: set[str]) -> None:
    files = modules(*readers)
    assert files
    for path in files:
        imported = imported_modules(path)
        for name in forbidden:
            up = {m for m in imported if m == f"coopik.{name}" or m.startswith(f"coopik.{name}.")}
            assert not up, f"{path.relative_to(SRC)} imports {sorted(up)}"


def test_the_checker_sees_relative_and_type_checking_imports() -> None:
    imported = imported_modules(SRC / "controller.py")
    assert "coopik.fast" in imported
    assert "coopik.state.StepState" in imported
    assert "coopik.state.StepState" in imported_modules(SRC / "tasks" / "base.py")  # TYPE_CHECKING
    assert "coopik.tasks.base" in imported_modules(SRC / "tasks" / "pose.py")
