"""``coopik bench``: recorded and random problems replayed to every solver, the JSON and the
plot it writes, the cross-check's exit status, and its errors for bad input."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import SCENARIOS

import coopik.solvers
from coopik.bench import (
    INEQUALITY_REFERENCE,
    random_problems,
    record_problems,
    replay,
    shifted_geometric_mean,
)
from coopik.cli import main
from coopik.problem import Solution, SolveStatus, TaskProblem
from coopik.solvers import available_solvers, make_solver
from coopik.solvers.closed_form import ClosedFormPinv

PAPER = SCENARIOS / "paper.yaml"
SHIPPED = sorted(SCENARIOS.glob("*.yaml"))
SHORT = ["--duration", "0.05", "--repeat", "1"]  # 10 steps of the paper's dt 0.005 per case


class Broken:
    """The reference's answer plus 1e-3 rad/s on every joint: a solver that is wrong."""

    name = "broken"

    def __init__(self) -> None:
        self.reference = ClosedFormPinv()
        self.inequality_reference = make_solver(INEQUALITY_REFERENCE)

    def solve(self, problem: TaskProblem) -> Solution:
        reference = self.inequality_reference if problem.has_inequalities else self.reference
        qdot = reference.solve(problem).qdot + 1e-3
        return Solution.of(problem, qdot, SolveStatus.SOLVED, "", self.name)


class Reusing:
    """Correct answers, but always in the same array: a returned qdot changes later."""

    name = "reusing"

    def __init__(self) -> None:
        self.reference = ClosedFormPinv()
        self.buffer: np.ndarray | None = None

    def solve(self, problem: TaskProblem) -> Solution:
        qdot = self.reference.solve(problem).qdot
        if self.buffer is None:
            self.buffer = np.empty_like(qdot)
        self.buffer[:] = qdot
        return Solution.of(problem, self.buffer, SolveStatus.SOLVED, "", self.name)


def test_bench_writes_json_and_plot_for_every_solver(tmp_path, capsys):
    out_json, out_png = tmp_path / "bench.json", tmp_path / "plots" / "bench.png"
    files = ["--json", str(out_json), "--plot", str(out_png)]
    status = main(["bench", str(PAPER), "--duration", "0.05", "--repeat", "2", *files])
    out = capsys.readouterr().out
    assert status == 0
    # the report fits 100 columns; the paths it echoes are the caller's (xdist's are longer)
    lines = out.replace(str(tmp_path), "DIR").splitlines()
    assert not [line for line in lines if len(line) > 100]
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads(out_json.read_text())
    assert {"platform", "python", "numpy", "cpu_count"} <= set(doc["machine"])
    assert doc["settings"]["repeat"] == 2
    assert doc["settings"]["reference"] == "closed-form-pinv"
    problems = doc["problems"]
    assert len(problems) == 4 * 10
    cases = ["min-norm", "obstacle", "obstacle+limits", "qp-hard"]
    assert [p["case"] for p in problems[::10]] == cases
    assert [p["step"] for p in problems[:10]] == list(range(10))
    solvers = available_solvers()
    closed = {"closed-form", "closed-form-pinv"}
    summary = doc["summary"]
    assert sorted(row["solver"] for row in summary) == sorted(solvers)
    assert [row["sgm_us"] for row in summary] == sorted(row["sgm_us"] for row in summary)
    assert summary[0]["sgm_ratio"] == 1.0
    for row in summary:
        # the closed forms refuse the 10 problems of qp-hard, which has hard inequalities:
        # refused, not failed, and not counted against their success
        assert row["refused"] == (10 if row["solver"] in closed else 0)
        assert row["failed"] == 0 and row["success_rate"] == 1.0
        assert row["median_us"] <= row["p90_us"] <= row["p99_us"]
        assert row["max_deviation"] < 1e-6
        assert row["max_primary_residual"] < 1e-6
        if row["solver"] in closed:
            assert row["max_inequality_violation"] is None
        else:
            assert 0.0 <= row["max_inequality_violation"] < 1e-7
        assert row["solver"] in out
    for name in solvers:
        raw = doc["solvers"][name]
        assert len(raw["times_us"]) == len(raw["status"]) == len(raw["deviation"]) == 40
        assert np.shape(raw["times_us_all"]) == (40, 2)
        assert raw["times_us"] == [min(pair) for pair in raw["times_us_all"]]
        assert set(raw["status"][:30]) <= {"solved", "damped"}
        assert raw["inequality_violation"][:30] == [None] * 30
        if name in closed:
            assert raw["status"][30:] == ["unsupported"] * 10
            assert raw["deviation"][30:] == [None] * 10
        else:
            assert set(raw["status"][30:]) <= {"solved"}
            assert all(v is not None and v < 1e-7 for v in raw["inequality_violation"][30:])
            assert all(d is not None and d < 1e-6 for d in raw["deviation"][30:])
    assert doc["solvers"]["closed-form-pinv"]["deviation"][:30] == [0.0] * 30
    assert doc["solvers"]["qp:quadprog"]["deviation"][30:] == [0.0] * 10


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_check_passes_on_the_shipped_scenarios(path, capsys):
    assert main(["bench", str(path), "--check", "--duration", "0.1", "--repeat", "1"]) == 0
    assert "check passed" in capsys.readouterr().out


def test_check_fails_and_names_a_broken_solver(monkeypatch, capsys):
    monkeypatch.setitem(coopik.solvers._REGISTRY, "broken", Broken)
    status = main(["bench", str(PAPER), "--check", "--solvers", "closed-form,broken", *SHORT])
    out = capsys.readouterr().out
    assert status == 1
    assert "check FAILED" in out
    assert "broken: 40 of 40 compared problems, worst 1.000e-03 rad/s" in out
    shown = re.findall(
        rf"\n    {re.escape(str(PAPER))}/([a-z+-]+)/step \d+ \(problem \d+\): 1\.000e-03", out
    )
    assert len(shown) == 5  # the worst five, then "... and 35 more"
    assert set(shown) <= {"min-norm", "obstacle", "obstacle+limits", "qp-hard"}
    assert "... and 35 more" in out
    assert "closed-form:" not in out
    # A looser tolerance lets it pass.
    assert main(["bench", str(PAPER), "--check", "--tolerance", "2e-3", *SHORT]) == 0


def test_a_solver_reusing_its_output_array_is_flagged(monkeypatch):
    monkeypatch.setitem(coopik.solvers._REGISTRY, "reusing", Reusing)
    result = replay(random_problems(5, 8, 3, 6, seed=1), ["reusing", "closed-form"])
    rows = {row["solver"]: row for row in result.summary()}
    assert rows["reusing"]["changed_after_return"] == 4  # all but the last
    assert rows["reusing"]["max_deviation"] < 1e-12  # measured on the answer as returned
    assert rows["closed-form"]["changed_after_return"] == 0


def test_step_breakdown(tmp_path, capsys):
    out_json = tmp_path / "b.json"
    args = ["--case", "obstacle", "--solvers", "closed-form", "--step", "--step-repeat", "3"]
    assert main(["bench", str(PAPER), *SHORT, *args, "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    assert "kinematics" in out
    assert "obstacle: step" in out
    (timing,) = json.loads(out_json.read_text())["step_breakdown"]
    assert timing["case"] == "obstacle" and timing["solver"] == "closed-form"
    assert set(timing["phases_us"]) == {
        "kinematics",
        "distances",
        "rows",
        "assembly",
        "solve",
        "step",
        "fast",
    }
    # closed-form on this case is one the fast step compiles: it was timed
    assert timing["phases_us"]["fast"] > 0


def test_unknown_solver_exits_2_listing_the_installed_ones(capsys):
    assert main(["bench", str(PAPER), "--solvers", "closed-form,magic"]) == 2
    err = capsys.readouterr().err
    assert "unknown solver 'magic'" in err
    for name in available_solvers():
        assert name in err


def test_bad_scenarios_exit_2(tmp_path, monkeypatch, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text(PAPER.read_text().replace("dt: 0.005", "dt: -0.005"))
    assert main(["bench", str(broken)]) == 2
    err = capsys.readouterr().err
    assert str(broken) in err and "dt" in err
    assert main(["bench", str(tmp_path / "none.yaml")]) == 2
    assert "no such scenario file" in capsys.readouterr().err
    assert main(["bench", str(PAPER), "--case", "nope"]) == 2
    assert "no case 'nope'" in capsys.readouterr().err
    monkeypatch.chdir(tmp_path)  # no configs/scenarios/paper.yaml here
    assert main(["bench"]) == 2
    assert "default scenario" in capsys.readouterr().err


def test_random_problems_are_well_posed_and_reproducible():
    problems = random_problems(20, 14, 6, 30, seed=3)
    assert len(problems) == 20
    for i, p in enumerate(problems):
        assert (p.source, p.step) == ("random", i)
        problem = p.problem
        assert problem.J_R.shape == (6, 14) and problem.J_C.shape == (30, 14)
        s = np.linalg.svd(problem.J_R, compute_uv=False)
        assert np.linalg.matrix_rank(problem.J_R) == 6 and s[0] / s[-1] < 1e3
        assert np.all((problem.weights >= 0.1) & (problem.weights <= 10.0))
        assert problem.damping == 0.0
    again = random_problems(20, 14, 6, 30, seed=3)
    other = random_problems(20, 14, 6, 30, seed=4)
    for a, b, c in zip(problems, again, other, strict=True):
        for field in ("J_R", "xdot_R", "J_C", "zdot", "weights"):
            np.testing.assert_array_equal(getattr(a.problem, field), getattr(b.problem, field))
        assert not np.array_equal(a.problem.J_R, c.problem.J_R)
    with pytest.raises(ValueError, match="1 <= m <= nq"):
        random_problems(1, 4, 6, 3)


def test_random_bench_agrees_with_the_reference(capsys):
    assert main(["bench", "--random", "20", "--size", "10:4:12", "--check", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "20 problems (0 case run(s), 20 random)" in out


def test_library_replay_and_summary():
    problems = record_problems([PAPER], case="obstacle", duration=0.05)
    assert [(p.case, p.step) for p in problems] == [("obstacle", k) for k in range(10)]
    result = replay(problems, ["closed-form", "daqp-direct"], repeat=2)
    assert [row["solver"] for row in result.summary()] in (
        ["closed-form", "daqp-direct"],
        ["daqp-direct", "closed-form"],
    )
    assert result.runs["closed-form"].seconds.shape == (10, 2)
    assert result.disagreements(1e-6) == []
    # every nonzero deviation is listed at tolerance 0, and each is within the 1e-6 above
    loose = result.disagreements(0.0)
    deviations = np.concatenate([np.nan_to_num(r.deviation) for r in result.runs.values()])
    assert len(loose) == np.count_nonzero(deviations > 0)
    assert all(0.0 < d.deviation <= 1e-6 for d in loose)
    json.dumps(result.to_json(), allow_nan=False)
    with pytest.raises(ValueError, match="installed: closed-form"):
        replay(problems, ["nope"])
    # A bare TaskProblem is accepted too.
    assert replay([problems[0].problem], ["closed-form"]).problems[0].label == "-/-/step 0"


def test_shifted_geometric_mean():
    shift = 10e-6
    t = np.array([1e-6, 1e-5, 1e-3])
    expected = np.exp(np.mean(np.log(t + shift))) - shift
    assert shifted_geometric_mean(t) == pytest.approx(expected, rel=1e-12)
    assert shifted_geometric_mean(np.full(4, 5e-5)) == pytest.approx(5e-5, rel=1e-12)
