"""A fast start: ``import coopik`` and the command line's help and refusals import none of the
heavy libraries (checked in fresh processes, by what is in ``sys.modules``), every public name
still imports, and YAML aliases are counted before any value is built (with libyaml's parser
or the pure-Python one)."""

from __future__ import annotations

import argparse
import importlib
import json
import subprocess
import sys

import pytest
import yaml
from conftest import SCENARIOS, load_benchmark

import coopik
from coopik import documents
from coopik.cli import main

PAPER = str(SCENARIOS / "paper.yaml")
HEAVY = ("scipy.optimize", "numba", "pinocchio", "matplotlib", "mujoco")
"""What a command that only answers or refuses must not import (seconds of start-up)."""
SUBCOMMANDS = ("run", "drive", "replay", "export", "bench", "sim", "sweep", "inspect", "solvers")

RUN_MAIN = """
import json, sys
from coopik.cli import main
try:
    status = main(json.loads(sys.argv[1]))
except SystemExit as exc:
    status = exc.code
heavy = [m for m in json.loads(sys.argv[2]) if m in sys.modules]
print(json.dumps({"status": status, "heavy": heavy}))
"""
"""Run the command line in this fresh process, then say which heavy modules it imported."""


def run_fresh(argv: list[str]) -> tuple[int, list[str], str]:
    """``coopik argv`` in a fresh Python: its exit status, the `HEAVY` modules it imported,
    and its stderr."""
    done = subprocess.run(
        [sys.executable, "-c", RUN_MAIN, json.dumps(argv), json.dumps(HEAVY)],
        capture_output=True,
        text=True,
        check=True,
    )
    report = json.loads(done.stdout.splitlines()[-1])
    return report["status"], report["heavy"], done.stderr


def test_import_coopik_imports_no_heavy_library():
    code = f"import sys, coopik; print([m for m in {list(HEAVY)!r} if m in sys.modules])"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_the_heavy_libraries_are_seen_once_a_name_needs_them():
    """The check of the test above can fail: a public name that needs pinocchio imports it."""
    code = "import sys, coopik; coopik.DualArm; print('pinocchio' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "True"


@pytest.mark.parametrize("name", coopik.__all__)
def test_every_public_name_imports(name):
    value = getattr(coopik, name)
    namespace: dict = {}
    exec(f"from coopik import {name}", namespace)
    assert namespace[name] is value
    assert name in dir(coopik)
    module = getattr(value, "__module__", None) or value.__name__
    assert module.startswith("coopik")


def test_star_import_gives_every_public_name():
    namespace: dict = {}
    exec("from coopik import *", namespace)
    assert set(coopik.__all__) <= set(namespace)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'NoSuchThing'"):
        coopik.NoSuchThing  # noqa: B018
    with pytest.raises(ImportError):
        exec("from coopik import NoSuchThing", {})


def test_the_public_names_are_the_modules_own():
    assert coopik.Scenario is importlib.import_module("coopik.scenario").Scenario
    assert coopik.ScenarioError is importlib.import_module("coopik.scenario").ScenarioError
    assert coopik.run is importlib.import_module("coopik.runner").run
    assert coopik.robots is importlib.import_module("coopik.robots")


@pytest.mark.parametrize(
    "argv",
    [["--version"], ["--help"]] + [[c, "--help"] for c in SUBCOMMANDS],
    ids=" ".join,
)
def test_version_and_help_import_no_heavy_library(argv):
    status, heavy, _ = run_fresh(argv)
    assert status == 0
    assert heavy == []


def test_every_subcommand_is_in_the_help_test():
    parser = importlib.import_module("coopik.cli").build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    choices = sub.choices
    assert set(choices) == set(SUBCOMMANDS)


def test_an_out_that_is_a_file_is_refused_before_pinocchio(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("mine\n")
    status, heavy, err = run_fresh(["run", PAPER, "--out", str(a_file)])
    assert status == 2
    assert "is a file, not a folder" in err
    assert heavy == []
    assert a_file.read_text() == "mine\n"


@pytest.mark.parametrize(
    "content, expected",
    [
        (None, "no such scenario file"),
        ("dt: [1, 2\n", "not valid YAML"),
        ("dt: -1\n", "dt"),
    ],
    ids=["missing", "bad YAML", "schema"],
)
def test_a_bad_scenario_file_is_refused_before_pinocchio(tmp_path, content, expected):
    path = tmp_path / "s.yaml"
    if content is not None:
        path.write_text(SCENARIOS.joinpath("paper.yaml").read_text() + content)
    status, heavy, err = run_fresh(["run", str(path), "--out", str(tmp_path / "out")])
    assert status == 2
    assert expected in err and err.startswith("error:") and err.count("\n") == 1
    assert heavy == []
    assert not (tmp_path / "out").exists()


def test_a_replay_of_a_folder_without_runs_is_refused_before_pinocchio(tmp_path):
    status, heavy, err = run_fresh(["replay", str(tmp_path)])
    assert status == 2
    assert "no saved results of any case" in err
    assert heavy == []


def test_a_missing_or_hostile_sweep_file_is_refused_before_pinocchio(tmp_path):
    out = str(tmp_path / "out")
    status, heavy, err = run_fresh(["sweep", str(tmp_path / "missing.yaml"), "--out", out])
    assert (status, heavy) == (2, [])
    assert "no such sweep file" in err
    bomb = tmp_path / "bomb.yaml"
    bomb.write_bytes(BOMB)
    status, heavy, err = run_fresh(["sweep", str(bomb), "--out", out])
    assert (status, heavy) == (2, [])
    assert "more than 100000" in err
    assert not (tmp_path / "out").exists()


def test_an_800_kb_alias_bomb_is_refused_before_pinocchio(tmp_path):
    bomb = load_benchmark("startup").alias_bomb(tmp_path / "bomb.yaml")
    assert bomb.stat().st_size > 700_000
    status, heavy, err = run_fresh(["run", str(bomb), "--out", str(tmp_path / "out")])
    assert status == 2
    assert "(YAML aliases?), more than 100000" in err
    assert heavy == []


def test_libyaml_reads_scenarios_where_pyyaml_has_it():
    if not yaml.__with_libyaml__:
        pytest.skip("this PyYAML was built without libyaml")
    assert documents.Loader is yaml.CSafeLoader


BOMB = b"a: &a [x, x, x, x, x, x, x, x, x, x]\n" + b"".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n".encode()
    for i in range(8)
)
"""Ten values, then eight levels of ten aliases each: over 10**9 values once expanded."""


@pytest.fixture(params=["libyaml", "python"])
def loader(request, monkeypatch):
    """Each of PyYAML's safe loaders in turn as the scenario reader's."""
    if request.param == "libyaml":
        if not yaml.__with_libyaml__:
            pytest.skip("this PyYAML was built without libyaml")
        monkeypatch.setattr(documents, "Loader", yaml.CSafeLoader)
    else:
        monkeypatch.setattr(documents, "Loader", yaml.SafeLoader)


@pytest.mark.parametrize(
    "data, expected",
    [
        (BOMB, "expands to 1.23e+09 values (YAML aliases?), more than 100000"),
        (b"a: " + b"[" * 20000 + b"]" * 20000 + b"\n", "nested too deeply to be a scenario"),
        (b"dt: [1, 2\n", "not valid YAML (line 2, column 1)"),
        (b"dt: " + b"9" * 5000 + b"\n", "a value cannot be read"),
    ],
    ids=["alias bomb", "deep nesting", "bad YAML", "huge integer"],
)
def test_both_loaders_refuse_hostile_yaml_alike(loader, tmp_path, data, expected):
    path = tmp_path / "hostile.yaml"
    path.write_bytes(data)
    with pytest.raises(coopik.ScenarioError) as error:
        documents.read_document(path)
    assert str(error.value).startswith(f"{path}: {expected}")


@pytest.mark.parametrize(
    "loader",
    ["libyaml", pytest.param("python", marks=pytest.mark.slow)],  # 10 s of CPU in pure Python
    indirect=True,
)
def test_aliases_are_counted_each_time_they_appear(loader, tmp_path):
    """The limit counts expanded values: 1 mapping + 2 keys + a 3-value list twice + merged
    keys, and a file of exactly the limit's size loads."""
    path = tmp_path / "s.yaml"
    path.write_text("base: &b {dt: 0.01}\nlist: &l [1, 2]\nagain: *l\nmerged: {<<: *b}\n")
    assert documents.read_document(path) == {
        "base": {"dt": 0.01},
        "list": [1, 2],
        "again": [1, 2],
        "merged": {"dt": 0.01},
    }
    values = 100_000 - 3  # the limit, less the mapping, its key and the list
    path.write_text("a: [" + ", ".join(["1"] * values) + "]\n")
    assert len(documents.read_document(path)["a"]) == values
    path.write_text("a: [" + ", ".join(["1"] * (values + 1)) + "]\n")
    with pytest.raises(coopik.ScenarioError, match="more than 100000"):
        documents.read_document(path)


def test_a_sweep_file_is_read_by_the_same_reader(tmp_path):
    from coopik.sweep import SweepError, load_sweep

    path = tmp_path / "sweep.yaml"
    path.write_bytes(BOMB)
    with pytest.raises(SweepError, match="more than 100000"):
        load_sweep(path)
    with pytest.raises(SweepError, match="no such sweep file"):
        load_sweep(tmp_path / "missing.yaml")


def test_the_run_still_refuses_what_only_the_robots_show(tmp_path, capsys):
    """The early check does not replace the full one: a q0 outside the joint limits."""
    document = yaml.safe_load(SCENARIOS.joinpath("paper.yaml").read_text())
    document["robots"][0]["q0"][0] = 100.0
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(document))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "outside the limits" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
