"""The command line: help with examples, --version, solvers, solver override, bad arguments,
progress and summary on and off a terminal."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from conftest import SCENARIOS
from rich.console import Console

import coopik
from coopik.cli import main
from coopik.cli._progress import progress_bar
from coopik.cli.run import print_summary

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
    assert main([*args, "--no-figures", "--out", str(out)]) == 0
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


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"coopik {coopik.__version__}"


def test_solvers_lists_every_solver_and_says_truly_which_honour_hard_constraints(capsys):
    assert main(["solvers"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = {line.split()[0]: line for line in lines[1:]}
    assert list(rows) == coopik.available_solvers()
    n = 3  # J_R asks qdot_0 = 1; a bound allows 0.5: a solver that honours it cannot say SOLVED
    problem = coopik.TaskProblem(
        np.eye(1, n), [1.0], np.zeros((0, n)), np.zeros(0), np.zeros(0), 0.1, ub=np.full(n, 0.5)
    )
    for name, row in rows.items():
        status = coopik.solve(problem, name).status
        honours = status is not coopik.SolveStatus.UNSUPPORTED
        assert ("no (refused)" not in row) == honours, (name, status)


def test_progress_is_one_plain_line_per_case_off_a_terminal_and_closes_when_stopped():
    stream = io.StringIO()
    bar = progress_bar("stop", stream)
    for k in range(1, 301):
        bar(k, 1100)
    assert stream.getvalue() == ""  # nothing until the case ends
    bar.close()
    bar.close()
    assert stream.getvalue() == f"{'stop':<20} 300/1100 steps\n"


def test_the_summary_is_a_coloured_rich_table_on_a_wide_terminal(tmp_path):
    scenario = coopik.load_scenario(SCENARIOS / "infeasible.yaml")
    stopped = coopik.run_case(scenario.case("stop"), duration=1.6)
    collided = coopik.run_case(coopik.load_scenario(PAPER).case("min-norm"))
    buffer = io.StringIO()
    console = Console(file=buffer, force_terminal=True, color_system="standard", width=200)
    print_summary([stopped, collided], console)
    text = buffer.getvalue()
    assert "\x1b[33mstopped at 1.500 s" in text  # yellow
    assert "\x1b[1;31myes" in text  # bold red: min-norm collided
    assert "stop: step 300 (t = 1.500 s): infeasible" in text
    narrow = io.StringIO()  # 80 columns: the plain table, no number cut short
    print_summary([stopped, collided], Console(file=narrow, force_terminal=True, width=80))
    assert "…" not in narrow.getvalue() and "stopped at 1.500 s" in narrow.getvalue()
