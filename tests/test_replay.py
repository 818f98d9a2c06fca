"""The HTML replay: what it embeds (no browser), and that a real browser draws the arms."""

from __future__ import annotations

import html
import json
import math
import os
import re
import struct
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import yaml
from browser import chromium, needs_chromium
from conftest import SCENARIOS

from coopik.replay import MAX_FRAMES, frame_indices, replay_data, write_replays
from coopik.results import TRAJECTORY_NPZ
from coopik.runner import run_case
from coopik.scenario import Case, load_scenario, scenario_from_document

pytestmark = pytest.mark.xdist_group("replay")  # one worker makes the `run` and `mesh_run`

PAPER = SCENARIOS / "paper.yaml"
ACTIVATION = 0.04
DURATION = 2.2  # the min-norm case is in contact from about 1.5 s to 2.2 s
OBSTACLES = {
    "ball": {"type": "sphere", "center": [0.45, 0.35, 0.35], "radius": 0.08},
    "post": {"type": "capsule", "a": [0.35, -0.67, 0.0], "b": [0.35, -0.67, 0.55], "radius": 0.04},
    "crate": {
        "type": "box",
        "center": [-0.35, -0.35, 0.2],
        "half_extents": [0.1, 0.08, 0.2],
        "rpy": [0.0, 0.0, 0.5],
    },
}


@pytest.fixture(scope="module")
def run():
    """The paper's min-norm case (the arms collide) with three obstacles added, 2.2 s."""
    document = yaml.safe_load(PAPER.read_text())
    document["obstacles"] = OBSTACLES
    document["cases"] = {"min-norm": document["cases"]["min-norm"]}
    case = scenario_from_document(document, PAPER).case("min-norm")
    return run_case(case, duration=DURATION), case


@pytest.fixture(scope="module")
def page(run, tmp_path_factory) -> Path:
    (path,) = write_replays(
        [run], tmp_path_factory.mktemp("replay"), activation_distance=ACTIVATION
    )
    return path


class _Tags(HTMLParser):
    """Every start tag with its attributes, and the text of each script element."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.scripts: list[tuple[dict, str]] = []
        self._script: dict | None = None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self._script = dict(attrs)
            self.scripts.append((self._script, ""))

    def handle_data(self, data):
        if self._script is not None:
            attrs, text = self.scripts[-1]
            self.scripts[-1] = (attrs, text + data)

    def handle_endtag(self, tag):
        if tag == "script":
            self._script = None


def _parse(path: Path) -> tuple[_Tags, dict]:
    tags = _Tags()
    tags.feed(path.read_text(encoding="utf-8"))
    (data,) = [text for attrs, text in tags.scripts if attrs.get("id") == "coopik-replay-data"]
    return tags, json.loads(data)


def test_page_is_self_contained(page):
    tags, _ = _parse(page)
    assert page.name == "replay.html" and page.parent.name == "min-norm"
    assert [p.name for p in page.parent.iterdir()] == ["replay.html"]  # no temporary left
    umask = os.umask(0)
    os.umask(umask)
    assert page.stat().st_mode & 0o777 == 0o666 & ~umask  # a plain file, not mkstemp's 0600
    for tag, attrs in tags.tags:
        if tag in ("script", "link", "img", "iframe", "source", "embed", "object"):
            for key in ("src", "href", "data"):
                assert key not in attrs, f"<{tag} {key}={attrs[key]!r}> loads something"
    scripts = [attrs for attrs, _ in tags.scripts]
    assert len(scripts) == 3  # the frames (JSON), three.js, the page
    assert all(attrs.get("type") in (None, "application/json") for attrs in scripts)
    text = page.read_text(encoding="utf-8")
    # The only URL anywhere is the XHTML namespace three.js passes to createElementNS.
    assert set(re.findall(r"https?://[^\s\"'`)<>]*", text)) <= {"http://www.w3.org/1999/xhtml"}
    assert not re.search(r"\bimport\s*\(|\bfetch\s*\(|XMLHttpRequest|importScripts", text)


def test_page_embeds_the_frames(run, page):
    result, case = run
    _, data = _parse(page)
    frames = data["frames"]
    n = len(result.record.t)
    assert len(frames["t"]) == min(n, MAX_FRAMES)
    assert frames["state"][0] == 0 and frames["state"][-1] == n - 1
    proximity = case.proximity()
    assert [s["link"] for s in data["sensors"]] == [s.link for s in proximity.sensors]
    assert {o["type"] for o in data["obstacles"]} == {"sphere", "capsule", "box"}
    assert data["activation_distance"] == ACTIVATION
    # Each frame holds the capsules' end points at its state (mm).
    for k in (0, len(frames["t"]) // 2, len(frames["t"]) - 1):
        state = frames["state"][k]
        case.system.update(result.record.q[state])
        a0, a1 = proximity.sensor_segments()
        got = np.array(frames["capsules_mm"][k]).reshape(-1, 6) / 1000
        np.testing.assert_allclose(got, np.hstack([a0, a1]), atol=6e-4)
        H1, _ = case.system.hand_poses()
        goal = H1 @ case.primary().target(result.record.t[state])[0]
        np.testing.assert_allclose(
            np.array(frames["targets"][k][0][:3]) / 1000, goal[:3, 3], atol=6e-4
        )
    # Red exactly where a pair is within the activation distance, obstacles included.
    names = [o["name"] for o in data["obstacles"]]
    for k, state in enumerate(frames["state"]):
        case.system.update(result.record.q[state])
        readings = proximity.read()
        close = {
            label.split("|")[1]
            for label, d in zip(readings.labels, readings.distance, strict=True)
            if d <= ACTIVATION
        }
        assert {names[i] for i in frames["hot_obstacles"][k]} == close & set(names)
        assert bool(frames["hot_capsules"][k]) == bool(close)
    hot = np.array([bool(h) for h in frames["hot_capsules"]])
    np.testing.assert_array_equal(hot, np.array(frames["min_distance"]) <= ACTIVATION)
    # Facts of this run (min-norm collides, the post is passed closely), not of the replay.
    assert hot.any() and not hot.all(), "the test run should have close and clear stretches"
    assert any(frames["hot_obstacles"]), "the test run should pass an obstacle closely"
    assert len(data["curves"]["t"]) == n


def test_frames_are_subsampled_keeping_the_closest_state(run):
    result, case = run
    data = replay_data(result, case, max_frames=50)
    states = data["frames"]["state"]
    assert len(states) <= 50 and states[0] == 0 and states[-1] == len(result.record.t) - 1
    assert int(np.argmin(result.record.min_distance)) in states
    assert list(frame_indices(np.arange(5.0), np.ones(5), 50)) == [0, 1, 2, 3, 4]
    with pytest.raises(ValueError, match="max_frames"):
        frame_indices(np.arange(5.0), np.ones(5), 1)
    with pytest.raises(ValueError, match="activation_distance"):
        replay_data(result, case, activation_distance=-0.1)


def test_saved_run_gives_the_same_page_data(run, tmp_path):
    result, case = run
    folder = result.save(tmp_path)
    (path,) = write_replays([(folder, case)], tmp_path)
    assert path == folder / "replay.html" and (folder / TRAJECTORY_NPZ).is_file()
    from_saved = replay_data(folder, case)
    from_result = replay_data(result, case)
    from_result["solver"] = None  # the NPZ does not keep the solver's name
    assert from_saved == from_result


def test_saved_run_of_another_system_is_refused(run, tmp_path):
    result, _ = run
    folder = result.save(tmp_path)
    other: Case = load_scenario(SCENARIOS / "torso.yaml").case()
    with pytest.raises(ValueError, match="does not belong"):
        replay_data(folder, other)
    with pytest.raises(FileNotFoundError, match=TRAJECTORY_NPZ):
        replay_data(tmp_path / "nothing", other)


def test_nothing_watched_gives_empty_curves(tmp_path):
    document = yaml.safe_load(PAPER.read_text())
    document["proximity"] = {"arm_pairs": False}
    # obstacle avoidance off: with it on, a scenario that watches nothing is refused
    document["cases"] = {"short": {"duration": 0.1, "secondary": {"obstacles": {"enabled": False}}}}
    case = scenario_from_document(document, PAPER).case("short")
    result = run_case(case)
    data = replay_data(result, case)
    assert data["pair_labels"] == [] and set(data["curves"]["min_distance"]) == {None}
    assert data["frames"]["closest_pair"][0] == -1 and not any(data["frames"]["hot_capsules"])
    (path,) = write_replays([(result, case)], tmp_path)
    assert "coopik-replay-data" in path.read_text(encoding="utf-8")


# --- in a real browser -------------------------------------------------------------------------

VIEW = (slice(0, 650), slice(0, 690))  # rows, columns of the 3D view in a 1000x700 window


def _screenshot(url: str, out: Path, profile: Path) -> np.ndarray:
    from PIL import Image

    chromium(url, profile, f"--screenshot={out}")
    with Image.open(out) as image:
        return np.asarray(image.convert("RGB"), dtype=int)


@needs_chromium
def test_browser_draws_the_arms(run, page, tmp_path):
    pytest.importorskip("PIL", reason="needs Pillow to read the screenshots")
    result, _ = run
    record = result.record
    start, closest = float(record.t[0]), float(record.t[np.argmin(record.min_distance)])
    assert record.min_distance.min() < 0 < record.min_distance[0]  # min-norm collides
    url = page.as_uri()
    dom = chromium(f"{url}#t={closest}", tmp_path / "profile-dom", "--dump-dom").stdout
    root = re.search(r"<html[^>]*>", dom).group(0)
    assert 'data-ready="1"' in root, root
    assert 'data-webgl="ok"' in root, f"WebGL did not start in headless Chromium: {root}"
    states = _parse(page)[1]["frames"]["state"]
    frame = int(re.search(r'data-frame="(\d+)"', root).group(1))
    assert abs(record.t[states[frame]] - closest) < 0.01  # the page read #t=...

    early = _screenshot(f"{url}#t={start}", tmp_path / "start.png", tmp_path / "profile-a")
    late = _screenshot(f"{url}#t={closest}", tmp_path / "closest.png", tmp_path / "profile-b")
    assert early.shape == late.shape == (700, 1000, 3)
    r, g, b = (early[VIEW][..., c] for c in range(3))
    blue = (b - r > 60) & (b > g)  # arm 1
    orange = (r - b > 100) & (g > 70)  # arm 2
    assert blue.sum() > 1500 and orange.sum() > 1500, (blue.sum(), orange.sum())
    r, g, b = (late[VIEW][..., c] for c in range(3))
    red = (r - b > 100) & (g < 70)  # the colliding pairs
    assert red.sum() > 1500, red.sum()
    changed = np.abs(early[VIEW] - late[VIEW]).max(axis=2) > 40
    assert changed.sum() > 3000, changed.sum()


def test_cli_run_html_and_replay_write_pages(tmp_path, capsys):
    from coopik.cli import main

    out = tmp_path / "out"
    paper = str(SCENARIOS / "paper.yaml")
    args = ["run", paper, "--case", "min-norm", "--duration", "0.1", "--out", str(out)]
    args.append("--no-figures")
    assert main(args) == 0
    assert not (out / "min-norm" / "replay.html").exists()
    assert main(["replay", str(out)]) == 0  # the scenario comes from metrics.json
    assert str(out / "min-norm" / "replay.html") in capsys.readouterr().out
    (out / "min-norm" / "replay.html").unlink()
    args.append("--html")
    assert main(args) == 0
    assert (out / "min-norm" / "replay.html").stat().st_size > 100_000
    assert main(["replay", str(tmp_path / "empty")]) == 2
    assert "no saved results" in capsys.readouterr().err


# --- visual meshes and the case's own activation distance ----------------------------------------

BOX_HALF = np.array([0.05, 0.04, 0.06])  # the STL box's half extents (m), before the scale
BOX_SCALE = (2.0, 1.0, 1.0)


def _box_stl(path: Path) -> Path:
    """A binary STL of an axis-aligned box centred at the origin (12 triangles)."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * BOX_HALF
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1)]
    faces += [(2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    body = bytearray(b"coopik test box".ljust(80, b" ") + struct.pack("<I", len(faces)))
    for face in faces:
        body += struct.pack("<3f", 0.0, 0.0, 0.0)
        for i in face:
            body += struct.pack("<3f", *corners[i])
        body += b"\0\0"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(bytes(body))
    return path


def _mesh_case(tmp_path: Path, duration: float = 0.2) -> Case:
    """The paper's case with two Panda copies whose URDF (in tmp_path) has mesh visuals.

    panda_link4's visual is ``meshes/box.stl`` (relative), panda_link6's is
    ``package://coopik_test/box.stl`` (found in a parent folder of the URDF's), and
    panda_link2's names a file that does not exist.
    """
    from coopik import robots

    _box_stl(tmp_path / "desc" / "robot" / "meshes" / "box.stl")
    _box_stl(tmp_path / "desc" / "coopik_test" / "box.stl")
    root = ET.fromstring(robots.path("panda").read_text())
    visuals = {
        "panda_link4": f'meshes/box.stl" scale="{" ".join(map(str, BOX_SCALE))}',
        "panda_link6": "package://coopik_test/box.stl",
        "panda_link2": "meshes/nowhere.stl",
    }
    for link in root.iter("link"):
        if link.get("name") in visuals:
            geometry = link.find("visual/geometry")
            geometry.clear()
            ET.SubElement(geometry, "mesh", filename="@@" + link.get("name"))
    text = ET.tostring(root, encoding="unicode")
    for name, mesh in visuals.items():
        text = text.replace(f'"@@{name}"', f'"{mesh}"')
    urdf = tmp_path / "desc" / "robot" / "panda.urdf"
    urdf.write_text(text)
    document = yaml.safe_load(PAPER.read_text())
    q0 = document["robots"][0]["q0"]
    document["robots"] = [
        {"urdf": str(urdf), "hand": "panda_hand_tcp", "q0": q0},
        {
            "urdf": str(urdf),
            "hand": "panda_hand_tcp",
            "base": {"position": [0.9, 0.0, 0.0], "rpy": [0.0, 0.0, math.pi]},
            "q0": q0,
        },
    ]
    document["sensors"] = {"links": [f"arm{k}_panda_link{i}" for k in (1, 2) for i in range(1, 8)]}
    document["cases"] = {"meshes": {"duration": duration}}
    return scenario_from_document(document, tmp_path / "meshes.yaml").case("meshes")


@pytest.fixture(scope="module")
def mesh_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("meshes")
    case = _mesh_case(tmp)
    return run_case(case), case, tmp


def test_meshes_are_embedded_once_and_placed_on_their_links(mesh_run):
    result, case, _ = mesh_run
    data = replay_data(result, case)
    # One file (box.stl at one scale) drawn on both arms' panda_link4; the package:// box is
    # another file; link 2's mesh is missing: listed, not drawn.
    assert [m["file"] for m in data["meshes"]] == ["box.stl", "box.stl"]
    links = [(v["link"], v["arm"], v["mesh"]) for v in data["visuals"]]
    assert links == [
        ("arm1_panda_link4", 1, 0),
        ("arm1_panda_link6", 1, 1),
        ("arm2_panda_link4", 2, 0),
        ("arm2_panda_link6", 2, 1),
    ]
    (missing_1, missing_2) = data["mesh_warnings"]
    assert "arm1_panda_link2" in missing_1 and "nowhere.stl" in missing_1
    assert "not found" in missing_1 and "arm2_panda_link2" in missing_2
    unit = data["mesh_unit"]
    scaled = np.array(data["meshes"][0]["vertices"]).reshape(-1, 3) * unit
    assert len(scaled) == 8 and len(data["meshes"][0]["faces"]) == 3 * 12
    np.testing.assert_allclose(np.abs(scaled), np.tile(BOX_HALF * BOX_SCALE, (8, 1)), atol=1e-4)
    plain = np.array(data["meshes"][1]["vertices"]).reshape(-1, 3) * unit
    np.testing.assert_allclose(np.abs(plain), np.broadcast_to(BOX_HALF, plain.shape), atol=1e-4)
    # Per frame, each visual's pose is its link frame's pose times the visual's origin.
    root = ET.fromstring(Path(case._resolve(case.spec.robots[0].urdf)).read_text())
    (link4,) = [link for link in root.iter("link") if link.get("name") == "panda_link4"]
    origin = link4.find("visual/origin")
    for k in (0, len(data["frames"]["t"]) - 1):
        case.system.update(result.record.q[data["frames"]["state"][k]])
        for i, name in ((0, "arm1_panda_link4"), (2, "arm2_panda_link4")):
            pose = case.system.frame_pose(name)
            expected = pose[:3, :3] @ np.array(origin.get("xyz").split(), float) + pose[:3, 3]
            got = data["frames"]["visuals"][k][i]
            np.testing.assert_allclose(np.array(got[:3]) / 1000, expected, atol=6e-4)


def test_shipped_robots_have_no_meshes(run):
    result, case = run
    data = replay_data(result, case)
    assert data["meshes"] == [] and data["visuals"] == [] and data["mesh_warnings"] == []
    assert data["frames"]["visuals"][0] == []


def test_large_meshes_are_decimated_and_the_budget_skips_the_rest(mesh_run, monkeypatch):
    import coopik.meshes as meshes

    result, case, _ = mesh_run
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 6)
    small = replay_data(result, case)
    assert all(len(m["faces"]) <= 3 * 6 for m in small["meshes"])
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 20_000)
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 400)  # room for one box, not two
    data = replay_data(result, case)
    assert len(data["meshes"]) == 1 and len(data["visuals"]) == 2
    assert sum("budget" in w for w in data["mesh_warnings"]) == 2


def test_activation_distance_defaults_to_the_cases_own(run, tmp_path):
    from coopik.replay import default_activation_distance

    result, case = run
    document = yaml.safe_load(PAPER.read_text())
    obstacles = document["secondary"]["obstacles"]
    assert case.spec.secondary.obstacles.enabled is False  # min-norm switches it off
    assert default_activation_distance(case) == 0.0
    assert replay_data(result, case)["activation_distance"] == 0.0
    assert replay_data(result, case, activation_distance=0.07)["activation_distance"] == 0.07

    def case_with(overrides: dict) -> Case:
        doc = yaml.safe_load(PAPER.read_text())
        doc["cases"] = {"c": overrides}
        return scenario_from_document(doc, PAPER).case("c")

    tasked = case_with({})
    assert tasked.spec.secondary.obstacles.enabled
    assert default_activation_distance(tasked) == obstacles["activation_distance"]
    damped = case_with(
        {
            "secondary": {"obstacles": {"enabled": False}},
            "constraints": {"collision_dampers": {"enabled": True, "influence_distance": 0.09}},
        }
    )
    assert default_activation_distance(damped) == 0.09
    # The page of a saved run colours with the case's distance unless told otherwise.
    short = run_case(tasked, duration=0.05)
    folder = short.save(tmp_path)
    (path,) = write_replays([(folder, tasked)], tmp_path)
    assert _parse(path)[1]["activation_distance"] == obstacles["activation_distance"]
    (path,) = write_replays([(folder, tasked)], tmp_path, activation_distance=0.0)
    assert _parse(path)[1]["activation_distance"] == 0.0


@needs_chromium
def test_browser_draws_the_meshes_and_lists_the_missing(mesh_run, tmp_path):
    pytest.importorskip("PIL", reason="needs Pillow to read the screenshots")
    result, case, _ = mesh_run
    # Contact only: no pair touches in this run, so every box shows its arm's colour.
    (page,) = write_replays([(result, case)], tmp_path, activation_distance=0.0)
    url = page.as_uri()
    dom = chromium(url, tmp_path / "profile-dom", "--dump-dom").stdout
    root = re.search(r"<html[^>]*>", dom).group(0)
    assert 'data-ready="1"' in root and 'data-webgl="ok"' in root, root
    assert 'data-meshes="4"' in root and 'data-mesh-warnings="2"' in root, root
    warnings = re.search(r'<ul id="mesh-warnings">(.*?)</ul>', dom, re.S).group(1)
    assert warnings.count("nowhere.stl") == 2 and "not found locally" in warnings
    # Only the meshes (no capsules): the boxes show in their arms' translucent colours.
    shot = _screenshot(f"{url}#capsules=0", tmp_path / "meshes.png", tmp_path / "profile-a")
    r, g, b = (shot[VIEW][..., c] for c in range(3))
    blue = (b - r > 30) & (b > g)
    orange = (r - b > 40) & (g > 70)
    assert blue.sum() > 300 and orange.sum() > 300, (blue.sum(), orange.sum())
    bare = _screenshot(f"{url}#capsules=0&meshes=0", tmp_path / "bare.png", tmp_path / "b")
    r, g, b = (bare[VIEW][..., c] for c in range(3))
    assert ((b - r > 30) & (b > g)).sum() < blue.sum() / 10


# What a script run after the page's own finds in the side panel: text or boxes that stick out
# of it or are clipped (scrollWidth past clientWidth), and the plots' axis labels.
_MEASURE = """<script>
(() => {
  const side = document.getElementById("side");
  const box = side.getBoundingClientRect();
  const style = getComputedStyle(side);
  const inner = box.left + side.clientLeft;  // past the border
  const left = inner + parseFloat(style.paddingLeft) - 0.5;
  const right = inner + side.clientWidth - parseFloat(style.paddingRight) + 0.5;
  const bad = [];
  if (side.scrollWidth > side.clientWidth) bad.push("the panel scrolls sideways");
  for (const el of side.querySelectorAll("*")) {
    if (el.scrollWidth > el.clientWidth + 1 && getComputedStyle(el).overflowX !== "visible") {
      bad.push(`clipped: ${el.textContent.slice(0, 80)}`);
    }
    const r = el.getBoundingClientRect();
    if (r.width > 0 && (r.left < left || r.right > right)) bad.push(`outside: <${el.tagName}>`);
  }
  const walk = document.createTreeWalker(side, NodeFilter.SHOW_TEXT);
  const range = document.createRange();
  for (let node = walk.nextNode(); node; node = walk.nextNode()) {
    range.selectNodeContents(node);
    const r = range.getBoundingClientRect();
    if (r.width > 0 && (r.left < left || r.right > right)) {
      bad.push(`text outside: ${node.textContent.slice(0, 80)}`);
    }
  }
  const root = document.documentElement;
  root.dataset.sideProblems = JSON.stringify(bad);
  root.dataset.readout = document.getElementById("readout").textContent;
  root.dataset.xLabels = JSON.stringify(
    [...side.querySelectorAll(".plot svg .x-label")].map((t) => t.textContent));
})();
</script>
</body>"""


@needs_chromium
def test_browser_side_panel_shows_long_names_whole(run, page, tmp_path):
    result, case = run
    text = page.read_text(encoding="utf-8")
    # Every joint and link name made 50 characters longer, one unbreakable word each.
    renamed = {}
    for name in (*case.system.joint_names, *{s.link for s in case.proximity().sensors}):
        renamed[name] = f"{name}_{'x' * 20}_mounted_on_the_left_fixture"
        text = (
            text.replace(f'"{name}"', f'"{renamed[name]}"')
            .replace(f'"{name}|', f'"{renamed[name]}|')
            .replace(f'|{name}"', f'|{renamed[name]}"')
        )
    assert text.count("_mounted_on_the_left_fixture") > len(renamed)
    long_page = tmp_path / "long.html"
    long_page.write_text(text.replace("</body>", _MEASURE), encoding="utf-8")
    closest = float(result.record.t[np.argmin(result.record.min_distance)])
    dom = chromium(f"{long_page.as_uri()}#t={closest}", tmp_path / "profile", "--dump-dom").stdout
    root = re.search(r"<html[^>]*>", dom).group(0)

    def attribute(name: str) -> str:
        return html.unescape(re.search(rf'data-{name}="([^"]*)"', root).group(1))

    problems = json.loads(attribute("side-problems"))
    assert not problems, "\n".join(problems)
    readout = attribute("readout")
    shown = [full for full in renamed.values() if full in readout]
    assert len(shown) >= 3, readout  # the margin's joint and the closest pair, each whole
    labels = json.loads(attribute("x-labels"))
    assert labels == ["time (s)", "time (s)"]
