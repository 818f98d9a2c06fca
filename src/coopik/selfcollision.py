"""Self-collision pairs: which links of one robot are watched against each other, and why not.

The candidates are the pairs of links with sensor capsules that lie in one arm at least two
joints apart (`joints_apart`), or join an arm to the rest of its robot (a torso, head, base or
pedestal that moves with neither arm alone). Arm 1 against arm 2 is not a self pair: those
pairs are watched as before (`Proximity`'s ``arm_pairs``), the other arm's base included.

The candidates are then filtered, like MoveIt's setup assistant does:

- by the robot's SRDF when one is given or found next to the URDF (`find_srdf`): its
  ``<disable_collisions link1= link2=>`` entries are dropped, with the SRDF's reason;
- else by an automatic collision matrix (`collision_matrix`), computed once and cached under
  the fit cache's folder (``$COOPIK_CACHE_DIR``), keyed by the model, the capsules and the
  settings: pairs in contact at the neutral pose on the meshes (coal, exact), pairs in contact
  in every sampled configuration, and pairs never closer than `NEVER_CLOSER` over `SAMPLES`
  random configurations within the joint limits (measured on the capsules, which never read
  more than the meshes, so a pair dropped as never close is never close on the meshes either).
"""

from __future__ import annotations

import hashlib
import json
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from .fitting import cache_dir, write_json_atomic
from .geometry import LinkCapsule
from .model import DualArm

MATRIX_VERSION = 2
"""Part of every matrix cache key: bump it when `collision_matrix` changes what it returns."""
SAMPLES = 1000
"""Random configurations the automatic matrix samples."""
NEVER_CLOSER = 0.05
"""m: a pair whose capsules are never closer than this over the samples is not watched."""
SEED = 0
"""The samples' random seed (the matrix is reproducible)."""

WATCHED = "watched"
ADJACENT = "fewer than two joints apart"
NO_ARM = "neither link moves with one arm alone"
NEUTRAL = "in contact at the neutral pose"
ALWAYS = "in contact in every sampled configuration"
NEVER = "never closer than {:g} m over {} random configurations"
SRDF = "disabled by the SRDF"

Pair = tuple[str, str]


@dataclass(frozen=True)
class SelfPairs:
    """The self pairs watched and, for every other candidate, why it is not.

    Attributes:
        reasons: per link pair (in candidate order), `WATCHED` or the reason it is not.
        source: where the filter came from: the SRDF path(s), or the matrix (and whether
            it was read from the cache).
    """

    reasons: dict[Pair, str]
    source: str

    @property
    def watched(self) -> tuple[Pair, ...]:
        """The link pairs watched."""
        return tuple(p for p, r in self.reasons.items() if r == WATCHED)

    def counts(self) -> dict[str, int]:
        """How many link pairs per reason (`WATCHED` included)."""
        out: dict[str, int] = {}
        for reason in self.reasons.values():
            out[reason] = out.get(reason, 0) + 1
        return out

    def summary(self) -> dict[str, Any]:
        """JSON-ready: the source, the counts per reason and the watched pairs."""
        return {
            "source": self.source,
            "counts": self.counts(),
            "watched": [f"{a}|{b}" for a, b in self.watched],
        }

    def table(self) -> str:
        """Every candidate pair with a flag: ``+`` watched, ``-`` not (and why)."""
        lines = [f"self-collision pairs ({self.source}):"]
        lines += [f"  {count:>5}  {reason}" for reason, count in self.counts().items()]
        for (a, b), reason in self.reasons.items():
            flag = "+" if reason == WATCHED else "-"
            lines.append(f"  {flag} {a}|{b}" + ("" if reason == WATCHED else f"  ({reason})"))
        return "\n".join(lines)


def joints_apart(system: DualArm, link_a: str, link_b: str) -> int:
    """How many moving joints lie on the kinematic tree's path between two links."""
    model = system.model
    chains = [
        list(model.supports[model.frames[system.frame_id(link)].parentJoint])
        for link in (link_a, link_b)
    ]
    common = 0
    for ja, jb in zip(*chains, strict=False):
        if ja != jb:
            break
        common += 1
    return len(chains[0]) + len(chains[1]) - 2 * common


def candidate_pairs(system: DualArm, sensors: Sequence[LinkCapsule]) -> dict[Pair, str]:
    """Every pair of sensor links that is not an arm 1 x arm 2 pair: `WATCHED` for the
    candidates, `ADJACENT` or `NO_ARM` for the others."""
    links = list(dict.fromkeys(s.link for s in sensors))
    out: dict[Pair, str] = {}
    for a, b in combinations(links, 2):
        arms = {system.arm_of(a), system.arm_of(b)}
        if arms == {1, 2}:
            continue
        if arms == {0}:
            out[(a, b)] = NO_ARM
        else:
            out[(a, b)] = WATCHED if joints_apart(system, a, b) >= 2 else ADJACENT
    return out


def find_srdf(urdf: str | Path) -> Path | None:
    """The SRDF shipped beside a URDF: in its folder or in ``../srdf/``, named as the URDF or
    as the longest ``<name>_`` prefix of its name (``ur5.srdf`` for ``ur5_robot.urdf``)."""
    urdf = Path(urdf)
    found = [p for d in (urdf.parent, urdf.parent.parent / "srdf") for p in d.glob("*.srdf")]
    exact = [p for p in found if p.stem == urdf.stem]
    if exact:
        return exact[0]
    prefixes = [p for p in found if urdf.stem.startswith(p.stem + "_")]
    return max(prefixes, key=lambda p: len(p.stem)) if prefixes else None


def srdf_disabled(path: str | Path) -> dict[frozenset[str], str]:
    """The SRDF's ``<disable_collisions>`` link pairs and their ``reason`` attributes."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ValueError(f"SRDF {str(path)!r} could not be read: {exc}") from None
    return {
        frozenset((e.get("link1", ""), e.get("link2", ""))): e.get("reason") or "no reason"
        for e in root.iter("disable_collisions")
    }


def _unprefixed(link: str) -> str:
    """A link's name in its own URDF (`DualArm.from_arms` prefixes two copies of one robot)."""
    for prefix in ("arm1_", "arm2_"):
        if link.startswith(prefix):
            return link.removeprefix(prefix)
    return link


def srdf_filter(candidates: dict[Pair, str], srdfs: Sequence[str | Path]) -> SelfPairs:
    """The candidates with every pair an SRDF of `srdfs` disables marked `SRDF`."""
    disabled: dict[frozenset[str], str] = {}
    for path in srdfs:
        disabled.update(srdf_disabled(path))
    reasons = dict(candidates)
    for (a, b), reason in candidates.items():
        if reason != WATCHED:
            continue
        for key in (frozenset((a, b)), frozenset((_unprefixed(a), _unprefixed(b)))):
            if key in disabled:
                reasons[(a, b)] = f"{SRDF} ({disabled[key]})"
                break
    return SelfPairs(reasons, "srdf " + ", ".join(str(p) for p in srdfs))


def _matrix_key(
    system: DualArm, sensors: Sequence[LinkCapsule], pairs: Sequence[Pair], settings: tuple
) -> str:
    """A hash of everything the matrix depends on: the kinematics, limits, capsules, the
    candidate pairs and the settings."""
    model = system.model
    h = hashlib.sha256(f"pairs{MATRIX_VERSION}{settings}".encode())
    for frame in model.frames:
        h.update(f"{frame.name}:{frame.parentJoint}".encode())
        h.update(frame.placement.homogeneous.tobytes())
    for placement in model.jointPlacements:
        h.update(placement.homogeneous.tobytes())
    h.update(system.lower.tobytes() + system.upper.tobytes())
    for s in sensors:
        h.update(f"{s.link}:{s.radius!r}".encode() + np.asarray([s.a, s.b], float).tobytes())
    h.update(repr(list(pairs)).encode())
    return h.hexdigest()


def _random_configurations(system: DualArm, samples: int, seed: int) -> np.ndarray:
    """`samples` configurations uniform within the joint limits (an angle in [-pi, pi] for a
    joint without limits)."""
    lower = np.where(np.isfinite(system.lower), system.lower, -np.pi)
    upper = np.where(np.isfinite(system.upper), system.upper, np.pi)
    return np.random.default_rng(seed).uniform(lower, upper, size=(samples, system.nq))


def collision_matrix(
    system: DualArm,
    sensors: Sequence[LinkCapsule],
    candidates: dict[Pair, str],
    samples: int = SAMPLES,
    never_closer: float = NEVER_CLOSER,
    seed: int = SEED,
    cache: Path | None = None,
) -> SelfPairs:
    """The candidates filtered by the automatic collision matrix (module docstring), read
    from `cache` (default: the fit cache's folder) when computed before."""
    from .proximity import Proximity  # proximity reads SelfPairs from this module

    pairs = [p for p, r in candidates.items() if r == WATCHED]
    key = _matrix_key(system, sensors, pairs, (samples, never_closer, seed))
    path = (cache or cache_dir()) / f"pairs-{key}.json"
    try:
        stored = json.loads(path.read_text())
        reasons = {**candidates, **{(a, b): r for a, b, r in stored}}
        return SelfPairs(reasons, "automatic collision matrix (cached)")
    except (OSError, ValueError, TypeError):
        pass
    verdict = dict.fromkeys(pairs, WATCHED)
    if pairs:
        proximity = Proximity(system, tuple(sensors), {}, False, self_pairs=pairs)
        index = {f"{a}|{b}": k for k, (a, b) in enumerate(pairs)}
        of_row = np.array([index[label] for label in proximity.labels])
        system.update(np.clip(np.zeros(system.nq), system.lower, system.upper))
        touching = _per_pair_min(proximity.read().distance, of_row, len(pairs)) <= 0.0
        if touching.any():
            exact = proximity.exact_distances(
                f"{a}|{b}" for (a, b), t in zip(pairs, touching, strict=True) if t
            )
            for label, d in exact.items():
                if d <= 0.0:
                    verdict[pairs[index[label]]] = NEUTRAL
        closest = np.full(len(pairs), np.inf)
        contacts = np.zeros(len(pairs), dtype=int)
        for q in _random_configurations(system, samples, seed):
            system.update(q)
            d = _per_pair_min(proximity.read().distance, of_row, len(pairs))
            closest = np.minimum(closest, d)
            contacts += d <= 0.0
        for k, pair in enumerate(pairs):
            if verdict[pair] != WATCHED:
                continue
            if contacts[k] == samples:
                verdict[pair] = ALWAYS
            elif closest[k] > never_closer:
                verdict[pair] = NEVER.format(never_closer, samples)
    write_json_atomic(path, [[a, b, r] for (a, b), r in verdict.items()])
    return SelfPairs({**candidates, **verdict}, "automatic collision matrix")


def _per_pair_min(distance: np.ndarray, of_row: np.ndarray, n: int) -> np.ndarray:
    """Per link pair, the smallest distance of its capsule pairs."""
    out = np.full(n, np.inf)
    np.minimum.at(out, of_row, distance)
    return out


def self_collision_pairs(
    system: DualArm,
    sensors: Sequence[LinkCapsule] | None = None,
    srdf: Sequence[str | Path] | None = None,
    urdfs: Sequence[str | Path] = (),
    cache: Path | None = None,
) -> SelfPairs:
    """The self pairs of `system`'s `sensors` (default: every capsule), filtered by the SRDFs
    `srdf`, else by those found beside `urdfs` (`find_srdf`; one that disables no pair is
    skipped), else by the automatic matrix.

    ``srdf=[]`` skips the SRDF lookup (the matrix decides).
    """
    sensors = tuple(system.capsules if sensors is None else sensors)
    candidates = candidate_pairs(system, sensors)
    if srdf is None:  # found ones count only when they disable something (kinova's does not)
        found = [p for p in (find_srdf(u) for u in urdfs if Path(u).is_file()) if p is not None]
        srdf = [p for p in dict.fromkeys(found) if srdf_disabled(p)]
    if srdf:
        return srdf_filter(candidates, srdf)
    return collision_matrix(system, sensors, candidates, cache=cache)
