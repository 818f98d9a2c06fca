"""Hostile scenario files (issue 13's mutation campaign, kept as regression cases): each is
refused before anything runs, with exit status 2 and one line naming the field, never a
traceback, a hang or a file outside ``--out``."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from conftest import SCENARIOS

import coopik
from coopik.cli import main
from coopik.runner import MAX_STEPS, planned_steps
from coopik.scenario import MAX_NODES

PAPER = SCENARIOS / "paper.yaml"


def _paper() -> dict:
    return yaml.safe_load(PAPER.read_text())


def _urdf(tmp_path: Path, text: str) -> Callable[[dict], None]:
    """An edit pointing robot 0 at a URDF file holding `text`."""
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    return lambda d: d["robots"][0].update(urdf=str(path), hand="tool")


ENTITY_BOMB = """<?xml version="1.0"?>
<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">
<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">]>
<robot name="&d;"><link name="base"/></robot>
"""

SPHERE = {"type": "sphere", "center": [0.4, 0.0, 1.5], "radius": 0.05}
CAPSULE = {"type": "capsule", "a": [0.4, 0.0, 1.5], "b": [0.4, 0.1, 1.5], "radius": 0.05}

# name: (edit of paper.yaml's document, the field the message must name)
MUTANTS: dict[str, tuple[Callable[[dict], None], str]] = {
    "q0 inf": (lambda d: d["robots"][0]["q0"].__setitem__(0, float("inf")), "robots.0.q0.0"),
    "waypoint nan": (
        lambda d: d["task"]["waypoints"][1]["position"].__setitem__(0, float("nan")),
        "task.cooperative.waypoints.1.position.0",
    ),
    "gain inf": (lambda d: d["task"]["gain"].update(position=float("inf")), "gain.position"),
    "damping inf": (lambda d: d["solver"].update(damping=float("inf")), "solver.damping"),
    "radius inf": (
        lambda d: d.update(obstacles={"s": {**SPHERE, "radius": float("inf")}}),
        "obstacles.s.sphere.radius",
    ),
    "negative radius": (
        lambda d: d.update(obstacles={"s": {**SPHERE, "radius": -0.1}}),
        "obstacles.s.sphere.radius",
    ),
    "box without extents": (
        lambda d: d.update(obstacles={"b": {"type": "box", "center": [0, 0, 0]}}),
        "obstacles.b.box.half_extents",
    ),
    "flat box": (
        lambda d: d.update(
            obstacles={"b": {"type": "box", "center": [0, 0, 0], "half_extents": [0.1, 0.0, 0.1]}}
        ),
        "obstacles.b.box.half_extents.1",
    ),
    "capsule of 2 coordinates": (
        lambda d: d.update(obstacles={"c": {**CAPSULE, "a": [0, 0]}}),
        "obstacles.c.capsule.a",
    ),
    "unknown daqp-direct option": (
        lambda d: d["solver"].update(name="daqp-direct", options={"primal_tolerance": 1e-9}),
        "solver.options",
    ),
    "unknown closed-form option": (
        lambda d: d["solver"].update(name="closed-form", options={"rcnd": 1e-9}),
        "solver.options",
    ),
    "unknown qp:osqp option": (
        lambda d: d["solver"].update(name="qp:osqp", options={"bogus": 1}),
        "solver.options",
    ),
    "bad closed-form option value": (
        lambda d: d["solver"].update(name="closed-form", options={"rcond": -1.0}),
        "solver.options",
    ),
    "long URDF path": (lambda d: d["robots"][0].update(urdf="x" * 5000), "robots.0.urdf"),
    "waypoint 1e300": (
        lambda d: d["task"]["waypoints"][1]["position"].__setitem__(2, 1e300),
        "task.cooperative.waypoints.1.position.2",
    ),
    "gain 1e300": (lambda d: d["task"]["gain"].update(orientation=1e300), "gain.orientation"),
    "base 1e300": (
        lambda d: d["robots"][1]["base"]["position"].__setitem__(0, 1e300),
        "robots.1.base.position.0",
    ),
    # a nonzero number below 1e-30: its Jacobian entries (5e-312) could not be posed
    "base 1e-300": (
        lambda d: d["robots"][1]["base"]["position"].__setitem__(0, 1e-300),
        "robots.1.base.position",
    ),
    "q0 outside its limits": (lambda d: d["robots"][1]["q0"].__setitem__(3, 3.0), "robots.1.q0.3"),
    "q0 of 1e300": (lambda d: d["robots"][0]["q0"].__setitem__(1, 1e300), "robots.0.q0.1"),
    "q0 too short": (lambda d: d["robots"][0].update(q0=[0.0, 0.1, 0.2]), "robots.0.q0"),
    # found by test_fuzz_scenarios and benchmarks/fuzz_scenarios.py
    "long link name": (lambda d: d["sensors"]["links"].__setitem__(0, "x" * 3000), "links.0"),
    "no sensor link": (lambda d: d["sensors"].update(links=[]), "sensors.links"),  # benchmark
    "activation below the floor": (
        lambda d: d["secondary"]["obstacles"].update(enabled=True, activation_distance=1e-300),
        "secondary.obstacles",
    ),
}


@pytest.mark.parametrize("what", list(MUTANTS))
def test_a_mutant_exits_2_with_one_line_naming_the_field(what, tmp_path, capsys):
    edit, field = MUTANTS[what]
    document = _paper()
    edit(document)
    path = tmp_path / "mutant.yaml"
    path.write_text(yaml.safe_dump(document))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert len(err) < 1000
    assert field in err
    assert "Traceback" not in err
    assert not out.exists()


def test_q0_of_the_wrong_length_names_the_robot_and_its_joint_count(tmp_path):
    document = _paper()
    document["robots"][0]["q0"] = [0.0, 0.1, 0.2]
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(coopik.ScenarioError, match=r"robots\[0\] \(panda\) has 7 joints"):
        coopik.load_scenario(path)


@pytest.mark.parametrize(
    ("what", "text", "expected"),
    [
        ("not XML", "this is not <xml", "is not valid XML"),
        ("entity bomb", ENTITY_BOMB, "declares XML entities"),
        ("not a robot", "<html><body/></html>", "expected <robot>"),
    ],
)
def test_a_bad_urdf_is_refused_naming_the_robot(what, text, expected, tmp_path):
    document = _paper()
    _urdf(tmp_path, text)(document)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(coopik.ScenarioError, match=r"robots\.0\.urdf") as error:
        coopik.load_scenario(path)
    assert expected in str(error.value)


FILES: dict[str, tuple[bytes, str]] = {
    "not UTF-8": (b"dt: 0.01\ndescription: \xff\xfe caf\xe9\n", "not UTF-8"),
    "deep nesting": (b"a: " + b"[" * 20000 + b"]" * 20000 + b"\n", "nested too deeply"),
    "5000-digit integer": (b"dt: " + b"9" * 5000 + b"\n", "cannot be read"),
    "alias bomb": (
        b"a: &a [x, x, x, x, x, x, x, x, x, x]\n"
        + b"".join(
            f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n".encode()
            for i in range(8)
        ),
        f"more than {MAX_NODES}",
    ),
    "a list": (b"- 1\n- 2\n", "must be a mapping"),
    "bad YAML": (b"dt: [1, 2\n", "not valid YAML"),
}


@pytest.mark.parametrize("what", list(FILES))
def test_a_hostile_file_exits_2_with_one_short_line(what, tmp_path, capsys):
    data, expected = FILES[what]
    path = tmp_path / "hostile.yaml"
    path.write_bytes(data)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and len(err) < 400, err
    assert expected in err
    assert not (tmp_path / "out").exists()


def test_a_directory_as_the_scenario_exits_2(tmp_path, capsys):
    assert main(["run", str(tmp_path)]) == 2
    assert "is a directory, not a scenario file" in capsys.readouterr().err


def test_a_misspelt_top_level_key_names_it_without_dumping_the_file(tmp_path, capsys):
    document = _paper()
    document["tsak"] = document.pop("task")
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(document))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "tsak: Extra inputs are not permitted" in err
    assert "task: Field required" in err
    assert "waypoints" not in err  # the document itself is not quoted
    assert "(case " not in err  # the error is the file's, not one case's


def test_an_error_in_a_case_names_the_case(tmp_path):
    document = _paper()
    document["cases"]["obstacle"]["solver"] = {"damping": -1.0}
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(coopik.ScenarioError, match=r"\(case 'obstacle'\): solver.damping"):
        coopik.load_scenario(path)


@pytest.mark.parametrize(
    ("duration", "dt"), [(1e9, 0.005), (3.9, 1e-12), (1e3, 1e-12)], ids=["long", "tiny", "both"]
)
def test_absurd_step_counts_are_refused_before_running(duration, dt, tmp_path, capsys):
    document = _paper()
    document.update(duration=duration, dt=dt)
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(document))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"more than the limit of {MAX_STEPS}" in err and "--max-steps" in err
    assert not (tmp_path / "out").exists()


def test_the_step_limit_can_be_raised_and_the_count_is_announced(tmp_path, capsys):
    case = coopik.load_scenario(PAPER).case("min-norm")
    assert planned_steps(case) == 1100  # 5.5 s / 0.005 s
    with pytest.raises(coopik.ScenarioError, match="more than the limit of 10"):
        planned_steps(case, max_steps=10)
    with pytest.raises(coopik.ScenarioError, match="shorter than one step"):
        planned_steps(case, duration=0.001)
    args = ["run", str(PAPER), "--case", "min-norm", "--duration", "0.05", "--max-steps", "10"]
    assert main([*args, "--no-figures", "--out", str(tmp_path / "out")]) == 0
    assert "1 case(s), 10 steps (min-norm 10)" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["/tmp/abs", ".", "..", "a/b", "", ".hidden", "x" * 65, "é"])
def test_case_names_that_are_not_safe_file_names_are_refused(name, tmp_path, capsys):
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "keep.txt").write_text("mine")
    document = _paper()
    document["cases"] = {name if name != "/tmp/abs" else str(victim): {}}
    path = tmp_path / "names.yaml"
    path.write_text(yaml.safe_dump(document))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--duration", "0.01"]) == 2
    assert "is not a safe file name" in capsys.readouterr().err
    assert (victim / "keep.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["names.yaml", "victim"]


def test_metrics_json_is_strict_json_even_when_a_value_is_infinite(tmp_path):
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case("min-norm")
    result = coopik.run_case(case, duration=0.02)
    result.record.min_distance[:] = float("inf")  # nothing watched: the distance is inf
    folder = result.save(tmp_path)

    def refuse(constant: str) -> None:
        raise ValueError(f"not JSON: {constant}")

    metrics = json.loads((folder / "metrics.json").read_text(), parse_constant=refuse)
    assert metrics["min_obstacle_distance"] is None
