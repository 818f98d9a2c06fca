"""Which capsule pairs are watched, and their distances at the current state.

With ``geometry="mesh"`` the same pairs are measured exactly on the URDF's elements instead
(`coopik.exact`).

Two kinds of pair: a sensor capsule on a link against a world obstacle, and a sensor capsule of
arm 1 against one of arm 2. Links that move with neither arm alone (a base, a torso) are paired
with obstacles only. All pairs of one kind are measured in one vectorised kernel call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .exact import ExactPairs
from .geometry import Box, Capsule, LinkCapsule, Sphere, capsule_box, capsule_capsule
from .model import DualArm

Array = NDArray[np.float64]
Obstacle = Sphere | Capsule | Box


@dataclass(frozen=True, eq=False)
class PairReadings:
    """Every watched pair at one state.

    Attributes:
        labels: ``"link_a|link_b"`` or ``"link_a|obstacle_name"`` per pair.
        distance: (P,) signed surface distance (m); <= 0 means contact or penetration.
        point_a: (P, 3) closest point on the sensor capsule (world).
        point_b: (P, 3) closest point on the other shape (world).
        normal: (P, 3) unit vector from shape b towards the sensor capsule.
        frame_a: (P,) frame index of the sensor capsule's link.
        frame_b: (P,) frame index of the other link, -1 for a world obstacle.
    """

    labels: tuple[str, ...]
    distance: Array
    point_a: Array
    point_b: Array
    normal: Array
    frame_a: NDArray[np.int64]
    frame_b: NDArray[np.int64]

    @property
    def min_distance(self) -> float:
        """The smallest distance of any pair (inf when there are none)."""
        return float(self.distance.min()) if self.distance.size else float("inf")


class Proximity:
    """The watched pairs for one system: sensors x obstacles, and arm 1 x arm 2 sensors."""

    def __init__(
        self,
        system: DualArm,
        sensors: tuple[LinkCapsule, ...] | None = None,
        obstacles: dict[str, Obstacle] | None = None,
        arm_pairs: bool = True,
        geometry: Literal["capsule", "mesh"] = "capsule",
    ) -> None:
        """Watch `sensors` (default: every capsule of the system) against `obstacles` and,
        when `arm_pairs`, against the other arm's sensors.

        `geometry` ``"capsule"`` (the default) measures the capsules with the vectorised
        kernels; ``"mesh"`` measures the URDF elements the sensor capsules stand for, meshes
        by their convex hulls, exactly with coal (`coopik.exact`): slower, one pair per
        element pair instead of per capsule pair.
        """
        if geometry not in ("capsule", "mesh"):
            raise ValueError(f"geometry must be 'capsule' or 'mesh', got {geometry!r}")
        self.geometry = geometry
        self.system = system
        self.sensors = tuple(system.capsules if sensors is None else sensors)
        self.obstacles = dict(obstacles or {})
        self._frames = np.array([system.frame_id(s.link) for s in self.sensors], dtype=np.int64)
        # Each link's placement is read once per step, even when it carries several capsules.
        links, self._link_of_sensor = np.unique(self._frames, return_inverse=True)
        self._links = [int(f) for f in links]  # pinocchio wants Python ints
        self._a = np.array([s.a for s in self.sensors], dtype=float).reshape(-1, 3)
        self._b = np.array([s.b for s in self.sensors], dtype=float).reshape(-1, 3)
        self._r = np.array([s.radius for s in self.sensors], dtype=float)
        arms = np.array([system.arm_of(s.link) for s in self.sensors], dtype=int)
        i1, i2 = np.flatnonzero(arms == 1), np.flatnonzero(arms == 2)
        self._arm_i, self._arm_j = (
            (np.repeat(i1, len(i2)), np.tile(i2, len(i1))) if arm_pairs else (np.zeros(0, int),) * 2
        )
        round_ = {k: o for k, o in self.obstacles.items() if not isinstance(o, Box)}
        boxes = {k: o for k, o in self.obstacles.items() if isinstance(o, Box)}
        self._round = self._obstacle_arrays(round_)
        self._boxes = boxes
        self.labels = self._make_labels(round_, boxes)
        self._exact = (
            ExactPairs(system, self.sensors, self.obstacles, arm_pairs)
            if geometry == "mesh"
            else None
        )
        if self._exact is not None:
            self.labels = self._exact.labels

    def _obstacle_arrays(self, round_: dict[str, Sphere | Capsule]) -> tuple[Array, Array, Array]:
        a = [o.center if isinstance(o, Sphere) else o.a for o in round_.values()]
        b = [o.center if isinstance(o, Sphere) else o.b for o in round_.values()]
        r = [o.radius for o in round_.values()]
        return (
            np.array(a, dtype=float).reshape(-1, 3),
            np.array(b, dtype=float).reshape(-1, 3),
            np.array(r, dtype=float),
        )

    def _make_labels(self, round_: dict, boxes: dict) -> tuple[str, ...]:
        links = [s.link for s in self.sensors]
        labels = [f"{links[i]}|{links[j]}" for i, j in zip(self._arm_i, self._arm_j, strict=True)]
        for names in (list(round_), list(boxes)):
            labels += [f"{link}|{name}" for link in links for name in names]
        return tuple(labels)

    def __len__(self) -> int:
        return len(self.labels)

    def summary(self) -> dict[str, Any]:
        """What is watched (JSON-ready): shapes, capsules and pairs, and the fit slack (m).

        ``shapes`` counts the `DualArm.shapes` (URDF collision elements) whose capsules are
        sensors, ``fitted`` those fitted to a mesh or box; the slack is the median of their
        median slacks and the worst of their worst (None without fitted shapes). Capsules
        given directly (not from a URDF element) count in ``capsules`` only.
        """
        sensors = {id(s) for s in self.sensors}
        shapes = [sh for sh in self.system.shapes if any(id(c) in sensors for c in sh.capsules)]
        fitted = [sh for sh in shapes if sh.kind in ("mesh", "box")]
        return {
            "shapes": len(shapes),
            "fitted": len(fitted),
            "capsules": len(self.sensors),
            "obstacles": len(self.obstacles),
            "pairs": len(self),
            "geometry": self.geometry,
            "fit_slack_median": float(np.median([sh.slack_median for sh in fitted]))
            if fitted
            else None,
            "fit_slack_worst": max(sh.slack_worst for sh in fitted) if fitted else None,
        }

    def sensor_segments(self) -> tuple[Array, Array]:
        """World end points (S, 3) of every sensor capsule at the last `DualArm.update`."""
        oMf = self.system.data.oMf
        H = np.array([oMf[f].homogeneous for f in self._links]).reshape(-1, 4, 4)
        H = H[self._link_of_sensor]
        R, p = H[:, :3, :3], H[:, :3, 3]
        return (
            np.einsum("sij,sj->si", R, self._a) + p,
            np.einsum("sij,sj->si", R, self._b) + p,
        )

    def read(self) -> PairReadings:
        """Distances, closest points and normals of every pair at the last update."""
        if self._exact is not None:
            return PairReadings(self.labels, *self._exact.read())
        a0, a1 = self.sensor_segments()
        parts = []
        frames_a, frames_b = [], []
        i, j = self._arm_i, self._arm_j
        if i.size:
            parts.append(capsule_capsule(a0[i], a1[i], self._r[i], a0[j], a1[j], self._r[j]))
            frames_a.append(self._frames[i])
            frames_b.append(self._frames[j])
        n_s = len(self.sensors)
        o0, o1, o_r = self._round
        if o_r.size and n_s:
            s = np.repeat(np.arange(n_s), len(o_r))
            o = np.tile(np.arange(len(o_r)), n_s)
            parts.append(capsule_capsule(a0[s], a1[s], self._r[s], o0[o], o1[o], o_r[o]))
            frames_a.append(self._frames[s])
            frames_b.append(np.full(s.size, -1))
        if self._boxes and n_s:
            boxes = list(self._boxes.values())
            s = np.repeat(np.arange(n_s), len(boxes))
            o = np.tile(np.arange(len(boxes)), n_s)
            rot = np.array([b.rotation for b in boxes])[o]
            ctr = np.array([b.center for b in boxes])[o]
            half = np.array([b.half_extents for b in boxes])[o]
            parts.append(capsule_box(a0[s], a1[s], self._r[s], rot, ctr, half))
            frames_a.append(self._frames[s])
            frames_b.append(np.full(s.size, -1))
        if not parts:
            empty = np.zeros((0, 3))
            none = np.zeros(0, dtype=np.int64)
            return PairReadings((), np.zeros(0), empty, empty, empty, none, none)
        return PairReadings(
            self.labels,
            np.concatenate([p.distance for p in parts]),
            np.concatenate([p.point_a for p in parts]),
            np.concatenate([p.point_b for p in parts]),
            np.concatenate([p.normal for p in parts]),
            np.concatenate(frames_a),
            np.concatenate(frames_b),
        )
