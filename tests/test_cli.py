"""The command line: help with examples, solver override, bad arguments."""

from __future__ import annotations

import json

import pytest
from conftest import SCENARIOS

from coopik.cli import main

PAPER = str(SCENARIOS / "paper.yaml")


@pytest.mark.parametrize("command", [[], ["run"], ["bench"], ["replay"], ["solvers"]])
def test_every_help_says_what_with_an_example(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert "example: coopik" in text


def test_run_with_another_solver_records_it(tmp_path):
    out = tmp_path / "out"
    args = ["run", PAPER, "--case", "obstacle", "--solver", "daqp-direct", "--duration", "0.05"]
    assert main([*args, "--out", str(out)]) == 0
    metrics = json.loads((out / "obstacle" / "metrics.json").read_text())
    assert metrics["solver"] == "daqp-direct"
    assert metrics["steps"] == 10


def test_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        main(["run", PAPER, "--duration", "-1", "--out", str(out)])
    assert exit_.value.code == 2
    capsys.readouterr()
    assert main(["run", PAPER, "--solver", "magic", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--solver 'magic' is not a solver; available: closed-form" in err
    assert err.count("\n") == 1
    assert not out.exists()
