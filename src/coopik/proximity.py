"""Which capsule pairs are watched, and their distances at the current state.

With ``geometry="mesh"`` the same pairs are measured exactly on the URDF's elements instead
(`coopik.exact`); ``exact=`` does so for some pairs only (a pair whose fit is too loose).

Three kinds of pair: a sensor capsule on a link against a world obstacle, a sensor capsule of
arm 1 against one of arm 2, and the self pairs asked for (`coopik.selfcollision`: links of one
arm, or an arm against the rest of its robot). Without self pairs, links that move with neither
arm alone (a base, a torso) are paired with obstacles only. All capsule pairs of one kind are
measured in one vectorised kernel call.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .exact import ExactPairs
from .geometry import Box, Capsule, LinkCapsule, Sphere, capsule_box, capsule_capsule
from .model import DualArm
from .selfcollision import SelfPairs
from .shapes import FITTED_KINDS

Array = NDArray[np.float64]
Obstacle = Sphere | Capsule | Box
_READ_FIELDS = ("distance", "point_a", "point_b", "normal", "frame_a", "frame_b")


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
    """The watched pairs for one system: sensors x obstacles, arm 1 x arm 2 sensors, and the
    self pairs asked for (`coopik.selfcollision`)."""

    def __init__(
        self,
        system: DualArm,
        sensors: tuple[LinkCapsule, ...] | None = None,
        obstacles: dict[str, Obstacle] | None = None,
        arm_pairs: bool = True,
        geometry: Literal["capsule", "mesh"] = "capsule",
        self_pairs: SelfPairs | Sequence[tuple[str, str]] = (),
        exact: Iterable[str] = (),
    ) -> None:
        """Watch `sensors` (default: every capsule of the system) against `obstacles`, when
        `arm_pairs` against the other arm's sensors, and the sensors of each link pair of
        `self_pairs` against each other (a `SelfPairs` also reports why others are not).

        `geometry` ``"capsule"`` (the default) measures the capsules with the vectorised
        kernels; ``"mesh"`` measures the URDF elements the sensor capsules stand for, meshes
        by their convex hulls, exactly with coal (`coopik.exact`): slower, one pair per
        element pair instead of per capsule pair. `exact` names pairs (labels ``"a|b"``)
        measured that way while the others stay capsules (a pair whose fit is too loose).
        """
        if geometry not in ("capsule", "mesh"):
            raise ValueError(f"geometry must be 'capsule' or 'mesh', got {geometry!r}")
        self.geometry = geometry
        self.system = system
        self.sensors = tuple(system.capsules if sensors is None else sensors)
        self.obstacles = dict(obstacles or {})
        self.self_pairs = self_pairs if isinstance(self_pairs, SelfPairs) else None
        link_pairs = tuple(self_pairs.watched if self.self_pairs else self_pairs)
        self._frames = np.array([system.frame_id(s.link) for s in self.sensors], dtype=np.int64)
        # Each link's placement is read once per step, even when it carries several capsules.
        links, self._link_of_sensor = np.unique(self._frames, return_inverse=True)
        self._links = [int(f) for f in links]  # pinocchio wants Python ints
        self._a = np.array([s.a for s in self.sensors], dtype=float).reshape(-1, 3)
        self._b = np.array([s.b for s in self.sensors], dtype=float).reshape(-1, 3)
        self._r = np.array([s.radius for s in self.sensors], dtype=float)
        self._pair_i, self._pair_j = self._sensor_pairs(arm_pairs, link_pairs)
        round_ = {k: o for k, o in self.obstacles.items() if not isinstance(o, Box)}
        boxes = {k: o for k, o in self.obstacles.items() if isinstance(o, Box)}
        self._round = self._obstacle_arrays(round_)
        self._boxes = boxes
        keys = self._keys = self._make_keys(round_, boxes)
        labels = self._labels_all = [f"{a}|{b}" for a, b in keys]
        exact = set(labels) if geometry == "mesh" else set(exact)
        unknown = sorted(exact - set(labels))
        if unknown:
            raise ValueError(f"exact pairs {unknown} are not watched")
        self._keep = np.array([label not in exact for label in labels], dtype=bool)
        exact_keys = list(
            dict.fromkeys(k for k, label in zip(keys, labels, strict=True) if label in exact)
        )
        self._exact = (
            ExactPairs(system, self.sensors, self.obstacles, exact_keys) if exact_keys else None
        )
        #: the pairs (labels, once each) measured exactly on the URDF elements
        self.measured_exactly: tuple[str, ...] = tuple(f"{a}|{b}" for a, b in exact_keys)
        kept = [label for label, keep in zip(labels, self._keep, strict=True) if keep]
        self.labels: tuple[str, ...] = tuple(kept) + (self._exact.labels if self._exact else ())

    def _sensor_pairs(
        self, arm_pairs: bool, link_pairs: Sequence[tuple[str, str]]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Sensor index pairs: arm 1 x arm 2 (when `arm_pairs`), then each link pair's."""
        arms = np.array([self.system.arm_of(s.link) for s in self.sensors], dtype=int)
        i1, i2 = np.flatnonzero(arms == 1), np.flatnonzero(arms == 2)
        i, j = [], []
        if arm_pairs:
            i, j = [np.repeat(i1, len(i2))], [np.tile(i2, len(i1))]
        on_link: dict[str, list[int]] = {}
        for k, s in enumerate(self.sensors):
            on_link.setdefault(s.link, []).append(k)
        for la, lb in link_pairs:
            ka, kb = on_link.get(la, []), on_link.get(lb, [])
            i.append(np.repeat(ka, len(kb)).astype(int))
            j.append(np.tile(kb, len(ka)).astype(int))
        if not i:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(i).astype(np.int64), np.concatenate(j).astype(np.int64)

    def _obstacle_arrays(self, round_: dict[str, Sphere | Capsule]) -> tuple[Array, Array, Array]:
        a = [o.center if isinstance(o, Sphere) else o.a for o in round_.values()]
        b = [o.center if isinstance(o, Sphere) else o.b for o in round_.values()]
        r = [o.radius for o in round_.values()]
        return (
            np.array(a, dtype=float).reshape(-1, 3),
            np.array(b, dtype=float).reshape(-1, 3),
            np.array(r, dtype=float),
        )

    def _make_keys(self, round_: dict, boxes: dict) -> list[tuple[str, str]]:
        """Each capsule pair's ``(link, link or obstacle)``, in `read`'s order."""
        links = [s.link for s in self.sensors]
        keys = [(links[i], links[j]) for i, j in zip(self._pair_i, self._pair_j, strict=True)]
        for names in (list(round_), list(boxes)):
            keys += [(link, name) for link in links for name in names]
        return keys

    def __len__(self) -> int:
        return len(self.labels)

    def summary(self) -> dict[str, Any]:
        """What is watched (JSON-ready): shapes, capsules and pairs, and the fit slack (m).

        ``shapes`` counts the `DualArm.shapes` (URDF collision elements) whose capsules are
        sensors, ``fitted`` those fitted (a mesh, box or cylinder); the slack is the median of their
        median slacks and the worst of their worst (None without fitted shapes). Capsules
        given directly (not from a URDF element) count in ``capsules`` only.
        ``measured_exactly`` lists the pairs measured on the URDF elements with capsules
        elsewhere; ``self_collision`` is `SelfPairs.summary` (None without a `SelfPairs`).
        """
        sensors = {id(s) for s in self.sensors}
        shapes = [sh for sh in self.system.shapes if any(id(c) in sensors for c in sh.capsules)]
        fitted = [sh for sh in shapes if sh.kind in FITTED_KINDS]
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
            "measured_exactly": list(self.measured_exactly) if self.geometry == "capsule" else [],
            "self_collision": self.self_pairs.summary() if self.self_pairs else None,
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
        if self.geometry == "mesh" and self._exact is not None:
            return PairReadings(self.labels, *self._exact.read())
        capsules = self._read_capsules()
        if self._exact is None:
            return capsules
        keep = self._keep
        return PairReadings(
            self.labels,
            *(
                np.concatenate((getattr(capsules, name)[keep], exact))
                for name, exact in zip(_READ_FIELDS, self._exact.read(), strict=True)
            ),
        )

    def exact_distances(self, labels: Iterable[str]) -> dict[str, float]:
        """The smallest exact distance (coal on the URDF elements, `coopik.exact`) of each
        watched pair of `labels` at the last update."""
        keys = dict(zip(self._labels_all, self._keys, strict=True))
        wanted = [keys[label] for label in dict.fromkeys(labels)]
        pairs = ExactPairs(self.system, self.sensors, self.obstacles, wanted)
        out: dict[str, float] = {}
        for label, d in zip(pairs.labels, pairs.read()[0], strict=True):
            out[label] = min(out.get(label, np.inf), float(d))
        return out

    def _read_capsules(self) -> PairReadings:
        """Every capsule pair (those measured exactly too, then labelled wrongly)."""
        a0, a1 = self.sensor_segments()
        parts = []
        frames_a, frames_b = [], []
        i, j = self._pair_i, self._pair_j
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
