"""The scripts in examples/ run as written and print what they promise; so do the docs' snippets.

Each example runs as a subprocess (``python examples/x.py``) from a foreign working directory,
so a script that only works from the repository root fails here.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys

import pytest
from conftest import REPO

EXAMPLES = REPO / "examples"
DOCS = REPO / "docs"


def run_example(name: str, tmp_path) -> str:
    """Run examples/<name> with this interpreter and this checkout's coopik; return stdout."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(REPO / "src"), env.get("PYTHONPATH", "")) if p
    )
    env["MPLBACKEND"] = "Agg"
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, f"{name} exited {done.returncode}:\n{done.stderr}"
    return done.stdout


def number(pattern: str, text: str) -> float:
    """The number captured by `pattern` in `text` (the test fails if it is not there)."""
    match = re.search(pattern, text)
    assert match, f"no line matching {pattern!r} in:\n{text}"
    return float(match.group(1))


def test_every_example_is_tested():
    tested = {"own_urdf_pair.py", "single_urdf_robot.py", "custom_task.py"}
    tested |= {"own_matrices.py", "read_results.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_own_urdf_pair(tmp_path):
    out = run_example("own_urdf_pair.py", tmp_path)
    assert "14 joints, hands ('panda_hand_tcp', 'iiwa_tool')" in out
    assert "statuses: ['solved']" in out
    assert number(r"final relative error: (\S+) m", out) < 1e-3
    assert number(r"closest approach between the arms: (\S+) m", out) > 0.0
    assert number(r"smallest joint-limit margin: (\S+) rad", out) > 0.0


def test_single_urdf_robot(tmp_path):
    out = run_example("single_urdf_robot.py", tmp_path)
    assert "9 joints in pinocchio's tree order" in out
    assert re.search(r"torso_joint\s+moves both hands \(shared\)", out)
    assert number(r"torso column has norm (\S+)", out) < 1e-12
    assert number(r"with joint limits .* at (\S+) rad", out) > 0.2
    assert number(r"min-norm .*final error (\S+) m", out) < 1e-3


def test_custom_task(tmp_path):
    out = run_example("custom_task.py", tmp_path)
    floor = number(r"keep it above (\S+) m", out)
    assert number(r"min-norm\s+lowest hand 2: (\S+) m", out) < floor  # it would go below
    assert number(r"keep_above lowest hand 2: (\S+) m", out) > floor  # the task holds it
    assert number(r"keep_above .*rows active in (\d+) steps", out) > 0
    assert number(r"keep_above .*relative error (\S+) m", out) < 1e-3


def test_own_matrices(tmp_path):
    out = run_example("own_matrices.py", tmp_path)
    assert "closed-form: solved" in out
    assert number(r"eq\. 15 with numpy pinv\| = (\S+)", out) < 1e-9
    assert "max |qdot_i - qdot_j|:" in out  # the cross-check table
    assert number(r"largest disagreement between any two solvers: (\S+) rad/s", out) < 1e-6
    assert number(r"differs from closed-form by (\S+)", out) < 1e-6


def test_read_results(tmp_path):
    out = run_example("read_results.py", tmp_path)
    assert "saved ['metrics.json', 'trajectory.csv', 'trajectory.npz']" in out
    assert re.search(r"trajectory\.csv: 1101 rows x \d+ columns: t, ", out)
    assert "completed: True" in out
    assert "collided: False" in out
    assert "joint_limits_violated: False" in out


# ------------------------------------------------------------------------------ the docs


def load_generator():
    """docs/hooks/generate.py, the MkDocs hook that renders the generated parts of the docs."""
    spec = importlib.util.spec_from_file_location(
        "coopik_docs_generate", DOCS / "hooks" / "generate.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_docs_quick_start_runs(capsys, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "index.md").read_text(), flags=re.S)
    assert blocks, "docs/index.md has a Python quick start"
    monkeypatch.chdir(REPO)
    exec(compile(blocks[0], "docs/index.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.startswith("False False")
    assert "max |qdot_i - qdot_j|:" in out


def test_docs_generated_parts_render():
    """Every marker of every page expands, and the schema tables cover every model."""
    generate = load_generator()
    from coopik import schema

    for page in DOCS.glob("*.md"):
        text = generate.expand(page.read_text(), page.name)
        assert "<!-- coopik:" not in text, page.name
    reference = generate.render_schema()
    for model in generate.schema_models():
        assert f"### {model.__name__} " in reference
        for field in model.model_fields:
            assert f"| `{field}` |" in reference, (model.__name__, field)
    reachable = set(generate.schema_models())
    specs = {
        obj
        for obj in vars(schema).values()
        if isinstance(obj, type) and issubclass(obj, schema.Strict) and obj is not schema.Strict
    }
    assert specs <= reachable, f"schema models not reachable from ScenarioSpec: {specs - reachable}"


@pytest.mark.xdist_group("docs")
def test_docs_build_strict(docs_build):
    """``mkdocs build --strict`` passes (where the docs extra is installed)."""
    site, done = docs_build
    assert done.returncode == 0, done.stderr
    assert "WARNING" not in done.stderr, done.stderr
    assert (site / "scenarios" / "index.html").is_file()
