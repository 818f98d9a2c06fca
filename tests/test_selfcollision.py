"""Self-collision pairs (SRDF, automatic matrix, cache) and the exact check at the start."""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import SCENARIOS, TORSO_URDF, random_q

import coopik
from coopik.packages import EXAMPLE_ROBOTS, example_robot_data_dir, example_robot_urdf
from coopik.scenario import Case, Scenario, StartContactWarning
from coopik.selfcollision import find_srdf, self_collision_pairs

try:
    example_robot_data_dir()
except ModuleNotFoundError:  # the robots extra (part of the test extra) is not installed
    pytest.skip("example-robot-data is not installed", allow_module_level=True)


def facing_pair(name: str) -> coopik.DualArm:
    """Two copies of an example-robot-data arm, arm 2 turned to face arm 1 0.9 m away."""
    urdf, hand = EXAMPLE_ROBOTS[name]
    base2 = np.eye(4)
    base2[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base2[:3, 3] = [0.9, 0.0, 0.0]
    arm = f"example-robot-data:{urdf}"
    return coopik.DualArm.from_arms(coopik.Arm(arm, hand), coopik.Arm(arm, hand, base=base2))


@pytest.fixture(  # the xArm (10 s of fitting, uncached) slow: the UR5 and the Panda check the same
    scope="module", params=("ur5", "panda", pytest.param("xarm7", marks=pytest.mark.slow))
)
def robot_pair(request) -> tuple[str, coopik.DualArm]:
    return request.param, facing_pair(request.param)


def mesh_objects(name: str, system: coopik.DualArm) -> dict[str, list]:
    """Per link of a `facing_pair`: pinocchio's own collision objects (BVH meshes as loaded,
    primitives) and their placements in the link, read independently of coopik's shapes."""
    path = example_robot_urdf(name)
    model = pin.buildModelFromUrdf(str(path))
    dirs = [str(example_robot_data_dir())]
    geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=dirs)
    out: dict[str, list] = {}
    for prefix in ("arm1_", "arm2_"):
        for obj in geometry.geometryObjects:
            frame = model.frames[obj.parentFrame]
            placement = frame.placement.actInv(obj.placement)
            out.setdefault(prefix + frame.name, []).append((obj.geometry, placement))
    assert all(system.model.existFrame(link) for link in out)
    return out


def mesh_distance(system: coopik.DualArm, objects: dict[str, list], la: str, lb: str) -> float:
    """coal's distance between the meshes of two links at the last update."""
    best = np.inf
    for (ga, Ma), (gb, Mb) in itertools.product(objects[la], objects[lb]):
        Ta = pin.SE3(system.data.oMf[system.frame_id(la)]) * Ma
        Tb = pin.SE3(system.data.oMf[system.frame_id(lb)]) * Mb
        d = coal.distance(
            ga,
            coal.Transform3s(Ta.rotation, Ta.translation),
            gb,
            coal.Transform3s(Tb.rotation, Tb.translation),
            coal.DistanceRequest(),
            coal.DistanceResult(),
        )
        best = min(best, float(d))
    return best


# ------------------------------------------------------------------------------- which pairs


def test_self_pairs_skip_neighbours_and_join_each_arm_to_the_torso():
    system = coopik.DualArm.from_urdf(TORSO_URDF, ("left_hand", "right_hand"))
    pairs = self_collision_pairs(system, srdf=[])
    reasons = pairs.reasons
    assert reasons[("left_link1", "left_link2")] != "watched"  # one joint apart
    assert reasons[("left_link2", "left_link4")] == "watched"  # two joints apart
    assert reasons[("torso_link", "left_link3")] == "watched"  # an arm against its torso
    assert not any({a, b} & {"right_link3"} and {a, b} & {"left_link3"} for a, b in reasons)
    table = pairs.table()
    assert "+ left_link2|left_link4" in table and "- left_link1|left_link2" in table


def test_the_srdf_beside_the_urdf_disables_its_pairs():
    urdf = example_robot_urdf("panda")
    srdf = find_srdf(urdf)
    assert srdf is not None and srdf.name == "panda.srdf"
    assert find_srdf(example_robot_urdf("ur5")).name == "ur5.srdf"  # ur5_robot.urdf's
    disabled = {
        frozenset((e.get("link1"), e.get("link2")))
        for e in ET.parse(srdf).getroot().iter("disable_collisions")
    }
    system = facing_pair("panda")
    pairs = self_collision_pairs(system, urdfs=[urdf, urdf])
    assert pairs.watched
    for a, b in pairs.watched:
        assert frozenset((a.removeprefix("arm1_"), b.removeprefix("arm1_"))) not in disabled
        assert frozenset((a.removeprefix("arm2_"), b.removeprefix("arm2_"))) not in disabled
    dropped = [r for r in pairs.reasons.values() if r.startswith("disabled by the SRDF")]
    assert dropped  # the SRDF removed some candidates


def test_the_matrix_is_computed_once_and_cached(tmp_path, robot_pair):
    _, system = robot_pair
    first = self_collision_pairs(system, srdf=[], cache=tmp_path)
    assert len(list(tmp_path.glob("*.json"))) == 1
    again = self_collision_pairs(system, srdf=[], cache=tmp_path)
    assert again.reasons == first.reasons and "cached" in again.source
    # a pair dropped as never close stays apart on fresh random configurations too
    never = [p for p, r in first.reasons.items() if r.startswith("never closer")]
    if never:
        proximity = coopik.Proximity(system, arm_pairs=False, self_pairs=never)
        rng = np.random.default_rng(3)
        for _ in range(20):
            system.update(random_q(system, rng, shrink=1.0))
            assert proximity.read().min_distance > 0.0


def test_watched_self_pairs_never_read_more_than_coal_on_the_meshes(robot_pair):
    """Random configurations of three robots: every watched self pair's capsule distance is at
    most 1 mm above coal's exact distance between the two links' meshes."""
    name, system = robot_pair
    pairs = self_collision_pairs(system, urdfs=[example_robot_urdf(name)] * 2)
    proximity = coopik.Proximity(system, arm_pairs=False, self_pairs=pairs)
    assert len(proximity) and proximity.summary()["self_collision"]["watched"]
    objects = mesh_objects(name, system)
    rng = np.random.default_rng(17)
    checked = 0
    for _ in range(4):
        system.update(random_q(system, rng, shrink=0.8))
        readings = proximity.read()
        capsule: dict[str, float] = {}
        for label, d in zip(readings.labels, readings.distance, strict=True):
            capsule[label] = min(capsule.get(label, np.inf), float(d))
        for label, d in capsule.items():
            la, lb = label.split("|")
            exact = mesh_distance(system, objects, la, lb)
            assert d <= max(exact, 0.0) + 1e-3, (label, d, exact)
            checked += 1
    assert checked > 40


# ----------------------------------------------------------------------- a run that folds in


def folding_scenario(tmp_path) -> Scenario:
    """The torso robot's hands brought 0.3 m apart: minimum norm folds the left forearm into
    its own upper arm; obstacle avoidance on the self pairs keeps them apart."""
    document = yaml.safe_load((SCENARIOS / "torso.yaml").read_text())
    document["system"]["urdf"] = str(TORSO_URDF)
    document["proximity"] = {"self_collision": True}
    document["task"]["waypoints"][1]["position"] = [0.0675, -0.30, -0.2895]
    document["secondary"] = {
        "obstacles": {"activation_distance": 0.1, "gain": 0.4, "rows": "normal"}
    }
    document["cases"] = {
        "min-norm": {"secondary": {"obstacles": {"enabled": False}}},
        "avoidance": {},
    }
    path = tmp_path / "fold.yaml"
    path.write_text(yaml.safe_dump(document))
    return coopik.load_scenario(path)


def closest_on_the_urdf(case: Case, q_path: np.ndarray, pairs) -> float:
    """The smallest coal distance over `q_path` between the URDF cylinders of `pairs`."""
    system = case.system
    model = pin.buildModelFromUrdf(str(TORSO_URDF))
    geometry = pin.buildGeomFromUrdf(model, str(TORSO_URDF), pin.COLLISION)
    objects: dict[str, list] = {}
    for obj in geometry.geometryObjects:
        frame = model.frames[obj.parentFrame]
        objects.setdefault(frame.name, []).append(
            (obj.geometry, frame.placement.actInv(obj.placement))
        )
    closest = np.inf
    for q in q_path:
        system.update(q)
        for la, lb in pairs:
            closest = min(closest, mesh_distance(system, objects, la, lb))
    return closest


def test_self_collision_avoidance_keeps_an_arm_off_itself(tmp_path):
    scenario = folding_scenario(tmp_path)
    for name, collides in (("min-norm", True), ("avoidance", False)):
        case = scenario.case(name)
        result = coopik.run_case(case)
        pairs = case.self_pairs().watched
        assert ("left_link2", "left_link4") in pairs
        closest = closest_on_the_urdf(case, result.record.q[::3], pairs)
        assert (closest < 0.0) == collides, (name, closest)
        assert result.metrics["collided"] == collides
        assert result.watched["self_collision"]["counts"]["watched"] == len(pairs)
    # the compiled step reads the self pairs as the reference does
    case = scenario.case("avoidance")
    fast, reference = case.controller(fast=True), case.controller(fast=False)
    a = fast.run(case.q0, 1.5).q
    b = reference.run(case.q0, 1.5).q
    np.testing.assert_allclose(a, b, atol=1e-8)


# ----------------------------------------------------------------------- contact at the start


def _inside_the_capsule_outside_the_mesh(shape) -> tuple[np.ndarray, float]:
    """A point (link frame) 2 mm inside `shape`'s capsule, as far as can be from its hull,
    and that distance to the hull (coal)."""
    capsule = shape.capsules[0]
    hull = shape.exact
    best, best_d = None, -np.inf
    for d in np.random.default_rng(0).normal(size=(300, 3)):
        d /= np.linalg.norm(d)
        end = capsule.a if d @ capsule.a >= d @ capsule.b else capsule.b
        point = end + (capsule.radius - 0.002) * d
        probe = pin.SE3(np.eye(3), point)
        gap = coal.distance(
            hull,
            coal.Transform3s(shape.placement.rotation, shape.placement.translation),
            coal.Sphere(1e-4),
            coal.Transform3s(probe.rotation, probe.translation),
            coal.DistanceRequest(),
            coal.DistanceResult(),
        )
        if gap > best_d:
            best, best_d = point, float(gap)
    return best, best_d


def start_scenario(tmp_path, obstacle: dict, base2=None, **proximity) -> Scenario:
    """ur5_pair.yaml's min-norm case with one sphere obstacle, `proximity` fields over the
    file's (capsules on every link, ``geometry: capsule``) and arm 2's base at `base2` (None:
    the file's)."""
    document = yaml.safe_load((SCENARIOS / "ur5_pair.yaml").read_text())
    document["obstacles"] = {"probe": obstacle}
    if base2 is not None:
        document["robots"][1]["base"]["position"] = base2
    document["proximity"] = document.get("proximity", {}) | proximity
    path = tmp_path / "start.yaml"
    path.write_text(yaml.safe_dump(document))
    return coopik.load_scenario(path)


def _probe_at(case: Case, link: str, point: np.ndarray, radius: float) -> dict:
    case.system.update(case.q0)
    world = case.system.data.oMf[case.system.frame_id(link)].act(point)
    return {"type": "sphere", "center": world.tolist(), "radius": radius}


def test_a_start_contact_through_the_fit_only_is_measured_exactly(tmp_path):
    base = start_scenario(tmp_path, {"type": "sphere", "center": [0, 0, 5.0], "radius": 0.01})
    case = base.case("min-norm")
    link = "arm1_upper_arm_link"
    shape = next(s for s in case.system.shapes if s.link == link and s.kind == "mesh")
    point, gap = _inside_the_capsule_outside_the_mesh(shape)
    assert gap > 0.005  # the probe is in the capsule's slack, clear of the mesh
    with pytest.warns(StartContactWarning, match=f"{link}\\|probe") as said:
        scenario = start_scenario(tmp_path, _probe_at(case, link, point, 1e-3))
        case = scenario.case("min-norm")
        controller = case.controller()
        case.proximity()  # the check is made once per case: no second warning
    said = [str(w.message) for w in said if issubclass(w.category, StartContactWarning)]
    assert len([m for m in said if "(case 'min-norm')" in m]) == 1, said
    assert controller.proximity.measured_exactly == (f"{link}|probe",)
    assert "measured exactly" in controller.fast_declined
    case.system.update(case.q0)
    readings = controller.proximity.read()
    d = min(d for lab, d in zip(readings.labels, readings.distance, strict=True) if "probe" in lab)
    assert d > 0.0  # the run reads the mesh, not the fat capsule


def test_a_start_contact_on_the_meshes_is_an_error_unless_allowed(tmp_path, capsys):
    """Arm 2's base moved onto arm 1's: two links touch on the meshes at q0 (exit 2); a link
    inside a world obstacle is a warning (the dampers may push out of it)."""
    far = {"type": "sphere", "center": [0.0, 0.0, 5.0], "radius": 0.01}
    with pytest.raises(
        coopik.ScenarioError, match=r"pair arm1_\w+\|arm2_\w+ is in contact at q0 .*-\d+\.\d mm"
    ):
        start_scenario(tmp_path, far, base2=[0.05, 0.0, 0.0])  # checked as the file loads
    from coopik.cli import main

    assert main(["run", str(tmp_path / "start.yaml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "allow_start_contact" in err[0]
    assert not (tmp_path / "out").exists()
    allowed = start_scenario(tmp_path, far, base2=[0.05, 0.0, 0.0], allow_start_contact=True)
    assert allowed.case("min-norm").controller() is not None
    base = start_scenario(tmp_path, far).case("min-norm")
    link = "arm1_forearm_link"
    shape = next(s for s in base.system.shapes if s.link == link and s.kind == "mesh")
    centre = 0.5 * (shape.capsules[0].a + shape.capsules[0].b)  # on the capsule's axis
    with pytest.warns(StartContactWarning, match="inside a world obstacle"):
        start_scenario(tmp_path, _probe_at(base, link, centre, 0.02))


def test_links_whose_fit_stays_loose_are_measured_exactly(tmp_path):
    far = {"type": "sphere", "center": [0.0, 0.0, 5.0], "radius": 0.01}
    case = start_scenario(tmp_path, far, geometry="auto").case("min-norm")  # the default
    loose = {s.link for s in case.system.shapes if s.kind == "mesh" and s.slack_worst > 0.02}
    watched = {c.link for c in case.sensors()}
    assert loose & watched  # some UR5 link's fit is looser than 2 cm
    controller = case.controller()
    exact = controller.proximity.measured_exactly
    assert exact and all(set(label.split("|")) & loose for label in exact)
    assert "measured exactly" in controller.fast_declined
    tight = start_scenario(tmp_path, far).case("min-norm").controller()
    assert tight.proximity.measured_exactly == () and tight.fast_declined is None
    case.system.update(case.q0)  # the exact reads never fall below the capsules' reads
    mixed, capsules = per_label(controller.proximity.read()), per_label(tight.proximity.read())
    assert mixed.keys() == capsules.keys()
    for label in exact:
        assert mixed[label] >= capsules[label] - 1e-6, label


def per_label(readings) -> dict[str, float]:
    """The smallest distance of each label."""
    out: dict[str, float] = {}
    for label, d in zip(readings.labels, readings.distance, strict=True):
        out[label] = min(out.get(label, np.inf), float(d))
    return out


def test_an_srdf_that_disables_nothing_leaves_it_to_the_matrix(tmp_path):
    (tmp_path / "urdf").mkdir()
    (tmp_path / "srdf").mkdir()
    urdf = tmp_path / "urdf" / "torso.urdf"
    urdf.write_text(TORSO_URDF.read_text())
    srdf = tmp_path / "srdf" / "torso.srdf"
    srdf.write_text('<robot name="torso"><group name="arm"/></robot>')
    system = coopik.DualArm.from_urdf(TORSO_URDF, ("left_hand", "right_hand"))
    assert find_srdf(urdf) == srdf
    assert "matrix" in self_collision_pairs(system, urdfs=[urdf]).source
    srdf.write_text(
        '<robot name="torso"><disable_collisions link1="left_link4" link2="left_link2" '
        'reason="Never"/></robot>'
    )
    pairs = self_collision_pairs(system, urdfs=[urdf])
    assert pairs.source == f"srdf {srdf}"
    assert pairs.reasons[("left_link2", "left_link4")] == "disabled by the SRDF (Never)"


def test_inspect_lists_the_self_pairs_and_why_the_others_are_not(capsys):
    from coopik.cli import main

    argv = ["inspect", str(TORSO_URDF), "--hands", "left_hand", "right_hand", "--picture", "none"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "self-collision pairs (automatic collision matrix" in out
    assert "watched" in out and "+ left_link2|left_link4" not in out  # counts only
    assert main([*argv, "--pairs"]) == 0
    out = capsys.readouterr().out
    assert "+ left_link2|left_link4" in out
    assert "- left_link1|left_link2  (fewer than two joints apart)" in out
