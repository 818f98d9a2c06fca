"""Singularity robustness of `ClosedForm`: adaptive damping of the primary task near kinematic
singularities of J_R, Chiaverini's singularity-robust secondary term near algorithmic ones, and
the singularities scenario (plain eq. 15 spikes, the robust settings stay within the limits)."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest
from conftest import SCENARIOS

import coopik
from coopik import plots
from coopik.cli import main
from coopik.problem import SolveStatus, TaskProblem
from coopik.runner import run_case
from coopik.solvers.closed_form import ClosedForm

ADAPTIVE = {"adaptive_damping": 0.2, "singular_region": 0.05}


def _orthonormal(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.linalg.qr(rng.standard_normal((n, n)))[0]


def _primary(rng: np.random.Generator, s: np.ndarray, n: int = 14) -> np.ndarray:
    """A ``len(s) x n`` J_R with singular values `s`."""
    m = len(s)
    return _orthonormal(rng, m) @ np.diag(s) @ _orthonormal(rng, n)[:m]


def _random_problem(rng: np.random.Generator, k: int, damping: float = 0.0) -> TaskProblem:
    J = rng.standard_normal((6, 14))
    return TaskProblem(
        J,
        rng.standard_normal(6),
        rng.standard_normal((k, 14)),
        rng.standard_normal(k),
        rng.uniform(0.5, 2.0, k),
        damping,
    )


@pytest.mark.parametrize("k", [0, 3, 8, 20])
@pytest.mark.parametrize("damping", [0.0, 0.05])
def test_adaptive_damping_is_zero_away_from_singularity(k, damping):
    rng = np.random.default_rng(k)
    problem = _random_problem(rng, k, damping)
    assert np.linalg.svd(problem.J_R, compute_uv=False)[-1] > ADAPTIVE["singular_region"]
    plain = ClosedForm().solve(problem)
    adaptive = ClosedForm(**ADAPTIVE).solve(problem)
    assert adaptive.status == SolveStatus.SOLVED == plain.status
    np.testing.assert_allclose(adaptive.qdot, plain.qdot, rtol=0, atol=1e-12)


def test_adaptive_lambda_follows_the_rule_and_is_continuous():
    solver = ClosedForm(adaptive_damping=0.3, singular_region=0.1)
    sigma = np.linspace(0.0, 0.2, 2001)
    lam = np.array([solver.adaptive_lambda(s) for s in sigma])
    inside = sigma < 0.1
    np.testing.assert_allclose(lam[inside] ** 2, (1 - (sigma[inside] / 0.1) ** 2) * 0.3**2)
    assert np.all(lam[~inside] == 0.0)
    assert lam[0] == pytest.approx(0.3)
    assert np.all(np.diff(lam) <= 0)  # rises as sigma_min falls
    assert np.abs(np.diff(lam)).max() < 0.02  # no jump, at the region's edge included
    assert ClosedForm().adaptive_lambda(0.0) == 0.0  # off by default


def test_adaptive_damping_rises_smoothly_and_bounds_the_primary_step():
    """J_R with its smallest singular value swept through the region: DAMPED inside it, the
    message gives sigma_min and lambda, qdot is the damped least-squares step (bounded by
    ||xdot|| / (2 lambda_max) at the rank loss) where the plain step grows like 1 / sigma_min."""
    rng = np.random.default_rng(7)
    U, V = _orthonormal(rng, 6), _orthonormal(rng, 14)[:6]
    xdot = U[:, -1] + 0.1 * rng.standard_normal(6)  # mostly along the vanishing direction
    solver = ClosedForm(**ADAPTIVE)
    lam_max, eps = ADAPTIVE["adaptive_damping"], ADAPTIVE["singular_region"]
    norms, residuals = [], []
    for smin in np.geomspace(2 * eps, 1e-9, 60):
        s = np.array([2.0, 1.5, 1.2, 1.0, 0.8, smin])
        J = U @ np.diag(s) @ V
        problem = TaskProblem(J, xdot, np.zeros((0, 14)), np.zeros(0), np.zeros(0))
        sol = solver.solve(problem)
        lam = solver.adaptive_lambda(smin)
        if smin >= eps:
            assert sol.status == SolveStatus.SOLVED and lam == 0.0
            assert sol.primary_residual < 1e-12
        else:
            assert sol.status == SolveStatus.DAMPED
            numbers = [float(x) for x in re.findall(r"= ([0-9.e+-]+)", sol.message)]
            assert numbers[0] == pytest.approx(smin, rel=1e-3)  # sigma_min
            assert numbers[-1] == pytest.approx(lam, rel=1e-3)  # lambda
            dls = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(6), xdot)
            np.testing.assert_allclose(sol.qdot, dls, atol=1e-10)
            assert np.linalg.norm(sol.qdot) <= np.linalg.norm(xdot) / (2 * lam) + 1e-12
            plain = ClosedForm().solve(problem)
            # without it the answer blows up (~1/sigma_min), is damped, or, once it is so large
            # that its primary rows are no longer met to their tolerance at the data's scale
            # (sigma_min ~ 1e-8 here), refused by the verdict
            assert np.linalg.norm(plain.qdot) > 0.5 / smin or plain.status in (
                SolveStatus.DAMPED,
                SolveStatus.FAILED,
            )
        norms.append(np.linalg.norm(sol.qdot))
        residuals.append(sol.primary_residual)
    # sigma / (sigma^2 + lambda^2) <= 1 / eps here (lambda_max >= eps): no step beyond the
    # region's edge, where the plain one reaches ||xdot|| / 1e-9
    assert max(norms) <= np.linalg.norm(xdot) / eps * (1 + 1e-9)
    assert norms[-1] <= np.linalg.norm(xdot) / (2 * lam_max) + 1.0
    assert np.all(np.diff(residuals) >= -1e-12)  # the residual grows as sigma_min falls
    # continuous at the region's edge: the damping switches on from zero
    steps = []
    for smin in (eps * (1 + 1e-9), eps * (1 - 1e-9)):
        J = U @ np.diag([2.0, 1.5, 1.2, 1.0, 0.8, smin]) @ V
        steps.append(solver.solve(TaskProblem(J, xdot, np.zeros((0, 14)), [], [])).qdot)
    np.testing.assert_allclose(steps[0], steps[1], atol=1e-6)


def _orthogonal_secondary(rng: np.random.Generator, J: np.ndarray, k: int) -> np.ndarray:
    """``k`` secondary rows in the null space of `J` (so ``J_C J_R' = 0``)."""
    Z = np.linalg.svd(J)[2][J.shape[0] :].T
    return rng.standard_normal((k, Z.shape[1])) @ Z.T


@pytest.mark.parametrize("compensation", [False, True])
def test_sr_equals_eq15_when_the_secondary_rows_are_orthogonal_to_the_primary(compensation):
    rng = np.random.default_rng(3)
    J = rng.standard_normal((6, 14))
    JC = _orthogonal_secondary(rng, J, 4)
    problem = TaskProblem(J, rng.standard_normal(6), JC, rng.standard_normal(4), np.ones(4))
    eq15 = ClosedForm().solve(problem)
    sr = ClosedForm(robust=True, sr_compensation=compensation).solve(problem)
    np.testing.assert_allclose(sr.qdot, eq15.qdot, atol=1e-10)
    assert sr.status == SolveStatus.SOLVED


def test_sr_keeps_the_primary_and_gives_up_secondary_exactness_otherwise():
    """With secondary rows not orthogonal to the primary ones the SR answer differs from eq. 15
    even far from any singularity: same (exact) primary task, larger secondary residual."""
    rng = np.random.default_rng(4)
    problem = _random_problem(rng, 4)
    eq15 = ClosedForm().solve(problem)
    for compensation in (False, True):
        sr = ClosedForm(robust=True, sr_compensation=compensation).solve(problem)
        assert sr.primary_residual < 1e-10 and eq15.primary_residual < 1e-10
        assert eq15.secondary_residual < 1e-10  # 4 rows in an 8-dimensional null space
        assert sr.secondary_residual > 1e-3


def test_sr_stays_bounded_near_an_algorithmic_singularity():
    """A secondary row tilting into the row space of J_R: eq. 15's step grows like 1 / delta,
    the SR step does not grow at all."""
    rng = np.random.default_rng(5)
    J = rng.standard_normal((6, 14))
    in_rows = J[0] / np.linalg.norm(J[0])
    out = _orthogonal_secondary(rng, J, 1)[0]
    out /= np.linalg.norm(out)
    xdot = rng.standard_normal(6)
    plain, robust = [], []
    deltas = np.geomspace(1e-1, 1e-7, 7)
    for delta in deltas:
        row = (in_rows + delta * out) / np.linalg.norm(in_rows + delta * out)
        problem = TaskProblem(J, xdot, row[None, :], np.array([1.0]), np.ones(1))
        plain.append(np.linalg.norm(ClosedForm().solve(problem).qdot))
        sol = ClosedForm(robust=True, sr_damping=0.05).solve(problem)
        assert sol.status == SolveStatus.SOLVED and sol.primary_residual < 1e-10
        robust.append(np.linalg.norm(sol.qdot))
    np.testing.assert_allclose(np.array(plain) * deltas, plain[0] * deltas[0], rtol=0.05)
    assert plain[-1] > 1e6  # eq. 15 blows up like 1 / delta
    q0 = np.linalg.norm(np.linalg.pinv(J) @ xdot)
    assert max(robust) <= q0 + 1.0 + 1e-9  # ||N (Q J_C)^+ Q zdot|| <= |zdot| / ||row|| = 1


@pytest.mark.parametrize(
    "options",
    [
        {"adaptive_damping": -1.0},
        {"adaptive_damping": np.inf},
        {"singular_region": 0.0},
        {"sr_damping": -0.1},
    ],
)
def test_bad_options_are_refused(options):
    with pytest.raises(ValueError, match=next(iter(options))):
        coopik.make_solver("closed-form", **options)


@pytest.fixture(scope="module")
def singularity_runs():
    scenario = coopik.load_scenario(SCENARIOS / "singularities.yaml")
    cases = {name: scenario.cases[name] for name in ("plain", "robust")}
    return cases, {name: run_case(case) for name, case in cases.items()}


def test_singularities_scenario_plain_spikes_and_robust_stays_within_the_limits(
    singularity_runs,
):
    cases, results = singularity_runs
    limit = cases["plain"].system.velocity_limit
    ratio = {name: float((np.abs(r.record.qdot) / limit).max()) for name, r in results.items()}
    metrics = {name: r.metrics for name, r in results.items()}
    for m in metrics.values():
        assert m["completed"]
        assert m["steps"] == 650
    # plain eq. 15: far above the limits (a spike of over 100 times a joint's limit)
    assert ratio["plain"] > 50
    assert metrics["plain"]["max_joint_speed_norm"] > 20 * limit.max()
    assert metrics["plain"]["damped_steps"]["count"] == 0
    # robust: every joint within its own limit, so within the largest one too
    assert ratio["robust"] <= 1.0
    assert metrics["robust"]["max_joint_speed"] <= limit.max()
    assert not metrics["robust"]["joint_limits_violated"]
    damped = metrics["robust"]["damped_steps"]
    assert damped["count"] > 100 and damped["first"] < damped["last"]
    assert metrics["robust"]["max_position_error"] < 0.1  # least squares while damped


def test_singularities_metrics_match_the_csv(singularity_runs, tmp_path):
    _, results = singularity_runs
    for result in results.values():
        folder = result.save(tmp_path)
        with open(folder / "trajectory.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, table = rows[0], np.array(rows[1:], dtype=float)
        columns = [i for i, name in enumerate(header) if name.endswith("_dot")]
        qdot = table[:, columns]
        metrics = json.loads((folder / "metrics.json").read_text())
        peak = np.linalg.norm(qdot, axis=1).max()
        assert metrics["max_joint_speed_norm"] == pytest.approx(peak, rel=1e-12)
        assert metrics["max_joint_speed"] == pytest.approx(np.abs(qdot).max(), rel=1e-12)
        steps = [k for k, s in enumerate(result.record.status) if s == SolveStatus.DAMPED]
        assert metrics["damped_steps"] == {
            "count": len(steps),
            "first": steps[0] if steps else None,
            "last": steps[-1] if steps else None,
        }


def test_plot_joint_speed_writes_a_png(singularity_runs, tmp_path):
    cases, results = singularity_runs
    limit = cases["plain"].system.velocity_limit
    for velocity_limit in (limit, None):
        path = plots.plot_joint_speed(list(results.values()), tmp_path / "js.png", velocity_limit)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_run_writes_the_joint_speed_figure(tmp_path, capsys):
    out = tmp_path / "out"
    scenario = str(SCENARIOS / "singularities.yaml")
    assert main(["run", scenario, "--out", str(out), "--case", "robust", "--duration", "0.2"]) == 0
    assert (out / "joint_speed.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "robust" in capsys.readouterr().out
