"""Scenario files: load and validate YAML, build the system and tasks, run cases.

``load_scenario(path)`` reads a file (`coopik.documents`: safe YAML, libyaml's parser), splits
off its ``cases`` (each a partial document deep-merged onto the base one) and validates every
case against `coopik.schema.ScenarioSpec` before anything runs. Any problem raises
`ScenarioError`, whose message names the file, the field path and what was expected.

Hostile files are refused, not run: files over `MAX_FILE_BYTES`, text that is not UTF-8,
nesting too deep for the parser, YAML aliases that expand past `MAX_NODES` values, unsafe case
names (they become folder names), URDFs that are not XML or declare entities, a ``q0`` outside
the joint limits, and solver options the solver does not take.
"""

from __future__ import annotations

import contextlib
import dataclasses
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from . import robots
from .constraints import (
    CollisionDampers,
    Constraint,
    JointAccelerationLimits,
    JointPositionLimits,
    JointVelocityLimits,
)
from .controller import Controller
from .documents import (  # noqa: F401 (MAX_*, BASE_CASE and _deep_merge: read here too)
    BASE_CASE,
    MAX_FILE_BYTES,
    MAX_NODES,
    ScenarioError,
    _deep_merge,
    _touches,
    case_specs,
    read_document,
)
from .geometry import Box, Capsule, LinkCapsule, Sphere
from .held import HeldObject, held_object
from .model import Arm, DualArm
from .packages import EXAMPLE_ROBOT_PREFIX, INSTALLED_PREFIX, packaged_urdf
from .problem import SolveStatus, TaskProblem
from .proximity import Obstacle, Proximity
from .schema import (
    MeshObstacleSpec,
    PoseSpec,
    RampSpec,
    RobotSpec,
    ScenarioSpec,
    SystemSpec,
    TrajectorySpec,
)
from .selfcollision import SelfPairs, self_collision_pairs
from .shapes import mesh_file_fit
from .solvers import Solver, available_solvers, make_solver
from .solvers.hierarchy import HierarchySolver
from .tasks import (
    AbsoluteTask,
    HandPose,
    IndependentTask,
    JointLimitAvoidance,
    ObstacleAvoidance,
    Ramp,
    RelativeTask,
    constant_target,
)
from .tasks.base import PrimaryTask, SecondaryTask, Weight
from .trajectory import PoseTrajectory, offset_pose, pose_from

MAX_URDF_BYTES = 50_000_000
"""The largest URDF read (bytes)."""
JOINT_LIMIT_TOLERANCE = 1e-9
"""How far outside its joint limits (rad or m) a ``q0`` entry may lie (round-off)."""


class StartContactWarning(UserWarning):
    """Watched pairs read in contact at ``q0``: only through their fitted capsules (they are
    measured exactly, coal on the URDF elements, for the run), or links inside a world
    obstacle."""


def _check_urdf(path: Path) -> None:
    """Refuse a URDF file that is too large, is not XML or declares entities (an entity
    expansion bomb); pinocchio parses it only after this."""
    if not path.is_file():
        return  # the model's own "not found" message names the shipped robots
    if path.stat().st_size > MAX_URDF_BYTES:
        raise ValueError(f"URDF {str(path)!r} is larger than {MAX_URDF_BYTES} bytes")
    data = path.read_bytes()
    if b"<!ENTITY" in data.upper():
        raise ValueError(f"URDF {str(path)!r} declares XML entities, which are not allowed")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ValueError(f"URDF {str(path)!r} is not valid XML: {exc}") from exc
    if root.tag != "robot":
        raise ValueError(f"URDF {str(path)!r} has root <{root.tag}>, expected <robot>")


def _check_options(name: str, options: dict[str, Any]) -> None:
    """A ValueError naming the options solver `name` does not take, or whose values it
    refuses (it is built once with them)."""
    if name == "daqp-direct":  # settings pass through to daqp, which ignores unknown ones
        import daqp

        known = set(daqp.Model().settings) | {"penalty", "eps", "warm_start"}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"daqp-direct takes no option {unknown}; it takes {sorted(known)}")
    try:
        solver = make_solver(name, **options)
    except TypeError as exc:
        raise ValueError(f"{name} does not take these options: {exc}") from exc
    except (ValueError, ArithmeticError) as exc:
        raise ValueError(f"{name} refuses these options: {exc}") from exc
    if options and name.startswith("qp:"):  # qpsolvers sees backend options only at a solve
        trivial = TaskProblem(np.eye(1, 2), [0.1], np.zeros((0, 2)), np.zeros(0), np.zeros(0), 0.1)
        solution = solver.solve(trivial)
        if solution.status is SolveStatus.FAILED:
            raise ValueError(
                f"{name} fails a trivial problem with these options: {solution.message}"
            )


def _cut(message: str, limit: int = 600) -> str:
    """`message` cut to `limit` characters (a list of every link name can be long)."""
    return message if len(message) <= limit else message[: limit - 3] + "..."


def _os_message(exc: BaseException) -> str:
    """An exception's message, an OSError's without its (possibly very long) file name."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc)[:300]


def pose_matrix(spec: PoseSpec) -> np.ndarray:
    """The 4x4 pose a `PoseSpec` describes."""
    return pose_from(spec.position, spec.rpy, spec.quaternion, spec.axis_angle)


def _weight(spec: float | RampSpec) -> Weight:
    return Ramp(spec.weight, spec.start, spec.full) if isinstance(spec, RampSpec) else spec


@dataclass(frozen=True)
class Case:
    """One runnable case: its name and validated spec, and what it builds."""

    name: str
    spec: ScenarioSpec
    source: Path
    override: dict | None = dataclasses.field(default=None, compare=False, repr=False)
    """What the case's entry under ``cases`` sets (None: the file has no ``cases``): an
    error elsewhere is the file's, and names no case."""

    def _resolve(self, urdf: str) -> str:
        if urdf in robots.names() or urdf.startswith((EXAMPLE_ROBOT_PREFIX, INSTALLED_PREFIX)):
            return urdf
        path = Path(urdf)
        return str(path if path.is_absolute() else (self.source.parent / path).resolve())

    def _dirs(self, spec: RobotSpec | SystemSpec) -> list[str]:
        """A robot's ``package_dirs``, relative ones read from the scenario file's folder."""
        return [str((self.source.parent / d).resolve()) for d in spec.package_dirs]

    def _fail(self, field: str, message: str) -> ScenarioError:
        """A `ScenarioError` at `field` (dotted), naming the case when its override sets it."""
        loc = tuple(int(p) if p.isdigit() else p for p in field.split("."))
        named = self.override is not None and _touches(self.override, loc)
        where = f"{self.source} (case {self.name!r})" if named else f"{self.source}"
        return ScenarioError(f"{where}: {field}: {_cut(message)}")

    @contextlib.contextmanager
    def _field(self, field: str) -> Iterator[None]:
        """Turn a ValueError raised while building `field` into a `ScenarioError` naming it."""
        try:
            yield
        except ScenarioError:
            raise
        except ValueError as exc:
            raise self._fail(field, str(exc)) from exc

    @cached_property
    def system(self) -> DualArm:
        """The `DualArm` the case describes."""
        spec = self.spec
        urdfs = (
            {f"robots.{i}.urdf": r.urdf for i, r in enumerate(spec.robots)}
            if spec.robots is not None
            else {"system.urdf": spec.system.urdf if spec.system else ""}
        )
        for field, urdf in urdfs.items():
            try:
                if urdf not in robots.names():
                    _check_urdf(Path(self._resolve(urdf)))
            except (ValueError, OSError) as exc:
                raise self._fail(field, _os_message(exc)) from exc
        try:
            if spec.robots is not None:
                arms = [
                    Arm(
                        self._resolve(r.urdf),
                        r.hand,
                        pose_matrix(r.base),
                        self._dirs(r),
                        None if r.tool is None else pose_matrix(r.tool),
                    )
                    for r in spec.robots
                ]
                return DualArm.from_arms(*arms)
            assert spec.system is not None
            s = spec.system
            tools = [None if t is None else pose_matrix(t) for t in s.tools]
            return DualArm.from_urdf(
                self._resolve(s.urdf),
                (s.hands[0], s.hands[1]),
                self._dirs(s),
                s.joints,
                s.locked,
                (tools[0], tools[1]),
            )
        except (ValueError, OSError, RuntimeError) as exc:  # RuntimeError: pinocchio's parser
            field = "robots" if spec.robots is not None else "system"
            raise self._fail(field, _os_message(exc)) from exc

    @cached_property
    def q0(self) -> np.ndarray:
        """The initial configuration: the robots' ``q0`` in order."""
        spec, system = self.spec, self.system
        names = list(system.joint_names)
        if spec.robots is not None:
            first = 0
            for i, robot in enumerate(spec.robots):
                count = int(np.count_nonzero(system.joint_arm == i + 1))
                if len(robot.q0) != count:
                    joints = names[first : first + count]
                    raise self._fail(
                        f"robots.{i}.q0",
                        f"has {len(robot.q0)} values, robots[{i}] ({robot.urdf}) has {count} "
                        f"joints {joints}",
                    )
                first += count
            q0 = [x for robot in spec.robots for x in robot.q0]
            fields = [
                f"robots.{i}.q0.{j}" for i, r in enumerate(spec.robots) for j in range(len(r.q0))
            ]
        else:
            assert spec.system is not None  # the schema requires one of the two
            q0 = spec.system.q0
            if len(q0) != system.nq:
                raise self._fail(
                    "system.q0", f"has {len(q0)} values, the system has {system.nq} joints {names}"
                )
            fields = [f"system.q0.{j}" for j in range(len(q0))]
        q = np.array(q0, dtype=float)
        tol = JOINT_LIMIT_TOLERANCE
        outside = np.flatnonzero((q < system.lower - tol) | (q > system.upper + tol))
        if outside.size:
            j = int(outside[0])
            raise self._fail(
                fields[j],
                f"{q[j]:g} is outside the limits [{system.lower[j]:g}, {system.upper[j]:g}] of "
                f"joint {names[j]!r}"
                + (f" (and {outside.size - 1} more)" if outside.size > 1 else ""),
            )
        return q

    def sensors(self) -> tuple[LinkCapsule, ...]:
        """The sensor capsules: the URDF's (filtered by ``sensors.links``) plus the listed ones."""
        spec = self.spec.sensors
        system = self.system
        kept = list(system.capsules)
        if spec.links is not None:
            known = {c.link for c in system.capsules} | {c.link for c in spec.capsules}
            for i, link in enumerate(spec.links):
                if link not in known:
                    raise self._fail(
                        f"sensors.links.{i}",
                        f"no capsule on link {link!r}; links with capsules: {sorted(known)}",
                    )
            kept = [c for c in kept if c.link in spec.links]
        added = []
        for i, c in enumerate(spec.capsules):
            try:
                system.frame_id(c.link)
            except ValueError as exc:
                raise self._fail(f"sensors.capsules.{i}.link", str(exc)) from exc
            added.append(LinkCapsule(c.link, np.array(c.a), np.array(c.b), c.radius))
        return tuple(kept + added)

    def obstacles(self) -> dict[str, Obstacle]:
        """The world obstacles by name."""
        out: dict[str, Obstacle] = {}
        for name, o in self.spec.obstacles.items():
            if o.type == "sphere":
                out[name] = Sphere(np.array(o.center), o.radius)
            elif o.type == "capsule":
                out[name] = Capsule(np.array(o.a), np.array(o.b), o.radius)
            elif o.type == "mesh":
                out.update(self._mesh_obstacle(name, o))
            else:
                rotation = pin.rpy.rpyToMatrix(np.array(o.rpy))
                out[name] = Box(np.array(o.center), np.array(o.half_extents), rotation)
        return out

    def _mesh_obstacle(self, name: str, spec: MeshObstacleSpec) -> dict[str, Capsule]:
        """A mesh obstacle as the world capsule(s) fitted to it."""
        path = Path(spec.file)
        path = path if path.is_absolute() else self.source.parent / path
        try:
            fit = mesh_file_fit(path, spec.scale)
        except (ValueError, FileNotFoundError) as exc:
            raise self._fail(f"obstacles.{name}.file", str(exc)) from exc
        R, p = pin.rpy.rpyToMatrix(np.array(spec.rpy)), np.array(spec.position)
        capsules = [
            Capsule(R @ a + p, R @ b + p, float(r))
            for a, b, r in zip(fit.a, fit.b, fit.radius, strict=True)
        ]
        if len(capsules) == 1:
            return {name: capsules[0]}
        return {f"{name}#{k}": c for k, c in enumerate(capsules)}

    def proximity(self) -> Proximity:
        """The watched pairs (self pairs too when asked), checked at ``q0`` (`_start_checked`)
        once per case; none while avoidance or dampers are on is an error (blindness)."""
        return self._checked_proximity

    @cached_property
    def _checked_proximity(self) -> Proximity:
        spec = self.spec.proximity
        sensors, obstacles = self.sensors(), self.obstacles()
        self_pairs = self.self_pairs(sensors) if spec.self_collision else ()
        geometry = self.geometry
        proximity = Proximity(self.system, sensors, obstacles, spec.arm_pairs, geometry, self_pairs)
        loose = self.loose_links(sensors)
        if loose and geometry == "capsule":
            exact = [label for label in proximity.labels if set(label.split("|")) & loose]
            proximity = Proximity(
                self.system, sensors, obstacles, spec.arm_pairs, "capsule", self_pairs, exact
            )
        wanted = self.spec.secondary.obstacles.enabled or (
            self.spec.constraints.collision_dampers.enabled
        )
        if wanted and not len(proximity):
            raise self._fail(
                "sensors",
                f"no pair is watched ({len(proximity.sensors)} capsules, "
                f"{len(proximity.obstacles)} obstacles), so avoidance and dampers would see "
                "nothing: give the links collision geometry, sensors.capsules or obstacles",
            )
        return self._start_checked(proximity)

    def loose_links(self, sensors: tuple[LinkCapsule, ...]) -> set[str]:
        """The sensor links with a shape whose worst slack exceeds ``proximity.exact_above``;
        unset: with ``geometry: auto``, the fitted shapes `coopik.shapes.LinkShape.loose`
        (worst slack above `coopik.fitting.SLACK_TARGET`; a cylinder is read as its capsule,
        never loose), with ``capsule``, none."""
        spec = self.spec.proximity
        limit = spec.exact_above
        if limit is None and spec.geometry != "auto":
            return set()
        watched = {id(c) for c in sensors}
        return {
            shape.link
            for shape in self.system.shapes
            if (shape.loose if limit is None else shape.slack_worst > limit)
            and any(id(c) in watched for c in shape.capsules)
        }

    @property
    def geometry(self) -> Literal["capsule", "mesh"]:
        """`coopik.Proximity`'s geometry for ``proximity.geometry`` (``auto``: capsules)."""
        return "mesh" if self.spec.proximity.geometry == "mesh" else "capsule"

    def self_pairs(self, sensors: tuple[LinkCapsule, ...] | None = None) -> SelfPairs:
        """The self-collision pairs (`coopik.selfcollision.self_collision_pairs`): filtered by
        ``proximity.srdf``, else the SRDF beside each URDF, else the automatic matrix."""
        spec = self.spec.proximity
        srdf = None
        if spec.srdf is not None:
            srdf = [str(self.source.parent / p) for p in spec.srdf]
            for i, path in enumerate(srdf):
                if not Path(path).is_file():
                    raise self._fail(f"proximity.srdf.{i}", f"no file {path!r}")
        with self._field("proximity.srdf"):
            return self_collision_pairs(self.system, sensors, srdf, self._urdf_paths())

    def _urdf_paths(self) -> list[Path]:
        """The case's URDF file(s), shipped and installed-package names resolved."""
        spec = self.spec
        robots_ = spec.robots if spec.robots is not None else [spec.system]
        names = [r.urdf for r in robots_ if r is not None]
        out = []
        for name in names:
            if name in robots.names():
                out.append(robots.path(name))
            elif (packaged := packaged_urdf(name)) is not None:
                out.append(packaged)
            else:
                out.append(Path(self._resolve(name)))
        return out

    def _start_checked(self, proximity: Proximity) -> Proximity:
        """`proximity` after the check at ``q0``: every pair the capsules read in contact is
        measured exactly (coal on the URDF elements). Two links in contact on the meshes too:
        an error naming the pair and the distance, unless ``proximity.allow_start_contact``
        (a link inside a world obstacle is a warning: a start the dampers push out of); in
        contact only through the fit: that pair is measured exactly for the run, with a
        warning."""
        self.system.update(self.q0)
        readings = proximity.read()
        touching = [
            label for label, d in zip(readings.labels, readings.distance, strict=True) if d <= 0.0
        ]
        if not touching:
            return proximity
        exact = proximity.exact_distances(touching)
        spec = self.spec.proximity
        real = {label: d for label, d in exact.items() if d <= 0.0}
        links = {k: d for k, d in real.items() if k.split("|")[1] not in proximity.obstacles}
        if links and not spec.allow_start_contact:
            label, d = min(links.items(), key=lambda item: item[1])
            others = f" (and {len(links) - 1} more)" if len(links) > 1 else ""
            raise self._fail(
                "proximity",
                f"pair {label} is in contact at q0 on the meshes (exact distance "
                f"{1e3 * d:.1f} mm){others}: move q0, or allow it with "
                "proximity.allow_start_contact: true",
            )
        where = f"{self.source} (case {self.name!r})"
        inside = sorted(set(real) - set(links))
        if inside and not spec.allow_start_contact:
            warnings.warn(
                f"{where}: {len(inside)} link(s) start inside a world obstacle: "
                + ", ".join(f"{label} ({1e3 * real[label]:.1f} mm)" for label in inside),
                StartContactWarning,
                stacklevel=2,
            )
        loose = [label for label, d in exact.items() if d > 0.0]
        if not loose or proximity.geometry == "mesh":
            return proximity
        warnings.warn(
            f"{where}: {len(loose)} pair(s) read in contact at q0 only through the fitted "
            "capsules, measured exactly for the run: "
            + ", ".join(f"{label} ({1e3 * exact[label]:.1f} mm on the meshes)" for label in loose),
            StartContactWarning,
            stacklevel=2,
        )
        return Proximity(
            self.system,
            proximity.sensors,
            proximity.obstacles,
            spec.arm_pairs,
            self.geometry,
            proximity.self_pairs or (),
            [*proximity.measured_exactly, *loose],
        )

    def _trajectory(
        self,
        spec: TrajectorySpec,
        current: np.ndarray,
        field: str,
        hand1: np.ndarray | None = None,
    ) -> PoseTrajectory:
        """`spec`'s waypoints joined, ``current: true`` at `current`; a relative-task
        waypoint's ``offset`` (`coopik.schema.OffsetSpec`) moves `current` or the previous
        waypoint, a world-frame one by `hand1`'s (hand 1's pose at the start) axes."""
        poses: list[np.ndarray] = []
        for i, w in enumerate(spec.waypoints):
            offset = getattr(w, "offset", None)  # only the relative task's waypoints have one
            if offset is None:
                poses.append(current if w.current else pose_matrix(w))
                continue
            if offset.from_ == "previous" and not poses:
                raise self._fail(
                    f"{field}.{i}.offset.from",
                    "previous: the first waypoint has none before it; use start",
                )
            base = poses[-1] if offset.from_ == "previous" else current
            with self._field(f"{field}.{i}.offset"):
                poses.append(offset_pose(base, pose_matrix(offset), offset.frame, hand1))
        try:
            return PoseTrajectory(poses, [w.time for w in spec.waypoints])
        except ValueError as exc:
            raise self._fail(field, str(exc)) from exc

    def primary(self) -> PrimaryTask:
        """The primary task, with ``current`` waypoints taken at ``q0``; refused when the
        robots have fewer joints than the task has rows (it could never be met)."""
        task = self.spec.task
        system = self.system
        rows = 6 if task.mode == "cooperative" else 12
        if system.nq < rows:
            raise self._fail(
                "task.mode",
                f"the {task.mode} task has {rows} rows (a full pose per "
                f"{'relative pose' if rows == 6 else 'hand'}) but the robots have only "
                f"{system.nq} joints ({', '.join(system.joint_names)}): it cannot be met",
            )
        system.update(self.q0)
        if task.mode == "cooperative":
            trajectory = self._trajectory(
                task, system.relative_pose(), "task.waypoints", system.hand_poses()[0]
            )
            with self._field("task.gain"):
                return RelativeTask(trajectory, task.gain.position, task.gain.orientation)
        hands = []
        for k, hand_spec in ((1, task.hand1), (2, task.hand2)):
            current = system.hand_poses()[k - 1]
            trajectory = self._trajectory(hand_spec, current, f"task.hand{k}.waypoints")
            gain = hand_spec.gain
            hands.append(HandPose(k, trajectory, True, True, gain.position, gain.orientation))
        return IndependentTask(hands[0], hands[1])

    def secondary(self) -> list[SecondaryTask]:
        """The enabled secondary tasks."""
        spec = self.spec.secondary
        out: list[SecondaryTask] = []
        if spec.obstacles.enabled:
            o = spec.obstacles
            with self._field("secondary.obstacles"):
                out.append(
                    ObstacleAvoidance(o.activation_distance, o.gain, _weight(o.weight), o.rows)
                )
        if spec.joint_limits.enabled:
            j = spec.joint_limits
            with self._field("secondary.joint_limits"):
                out.append(JointLimitAvoidance(j.margin, j.gain, _weight(j.weight)))
        system = self.system
        system.update(self.q0)
        for i, h in enumerate(spec.hand_pose):
            if not h.enabled:
                continue
            start = system.hand_poses()[h.hand - 1]
            with self._field(f"secondary.hand_pose.{i}"):
                target = start if h.target is None else pose_matrix(h.target)
                task = HandPose(
                    h.hand,
                    constant_target(target),
                    h.position,
                    h.orientation,
                    h.gain.position,
                    h.gain.orientation,
                    h.weight,
                )
            out.append(task)
        absolute = spec.absolute
        if absolute is not None and absolute.enabled:
            path = self._trajectory(
                absolute, system.absolute_pose(), "secondary.absolute.waypoints"
            )
            gain = absolute.gain
            with self._field("secondary.absolute"):
                out.append(
                    AbsoluteTask(
                        path,
                        absolute.position,
                        absolute.orientation,
                        gain.position,
                        gain.orientation,
                        absolute.weight,
                    )
                )
        return out

    def constraints(
        self, velocity_limit: np.ndarray | None = None, acceleration_limit: np.ndarray | None = None
    ) -> list[Constraint]:
        """The enabled hard constraints, at the system's joint limits or at `velocity_limit`
        and `acceleration_limit` (per joint; see `controller`)."""
        spec = self.spec.constraints
        dt = self.spec.dt
        out: list[Constraint] = []
        if spec.joint_positions.enabled:
            p = spec.joint_positions
            with self._field("constraints.joint_positions"):
                out.append(JointPositionLimits(dt, p.margin, p.gain, p.braking, acceleration_limit))
        if spec.joint_velocities.enabled:
            with self._field("constraints.joint_velocities"):
                out.append(JointVelocityLimits(spec.joint_velocities.scale, velocity_limit))
        if spec.joint_accelerations.enabled:
            scale = spec.joint_accelerations.scale
            with self._field("constraints.joint_accelerations"):
                out.append(JointAccelerationLimits(dt, scale, acceleration_limit))
        if spec.collision_dampers.enabled:
            c = spec.collision_dampers
            with self._field("constraints.collision_dampers"):
                out.append(CollisionDampers(c.influence_distance, c.safety_distance, c.xi))
        return out

    def controller(
        self,
        solver: str | None = None,
        fast: bool | None = None,
        *,
        velocity_limit: np.ndarray | None = None,
        acceleration_limit: np.ndarray | None = None,
    ) -> Controller:
        """The controller for this case (`solver` overrides the file's, and its ``priority``:
        the case is then solved flat by that solver). `fast` overrides ``solver.fast``, whose
        ``true`` applies only to the file's own solver (another one compiles when it can).

        `velocity_limit` (rad/s, m/s) and `acceleration_limit` (rad/s^2, m/s^2), per joint:
        the limits the case's hard constraints plan within instead of the system's (None: the
        system's; the system is not changed), e.g. the lower ones of a robot's driver
        (`coopik.drive.CaseController`). Constraints the file leaves off stay off."""
        spec = self.spec.solver
        if fast is None:
            fast = None if spec.fast and solver is not None else spec.fast
        secondary = self.secondary()
        chosen: str | Solver = solver or spec.name
        if solver is None and self.spec.priority is not None:
            chosen = self._hierarchy_solver(secondary)
        elif chosen not in available_solvers():
            raise self._fail(
                "solver.name", f"unknown solver {chosen!r}; available: {available_solvers()}"
            )
        else:
            try:
                _check_options(str(chosen), dict(spec.options))
            except ValueError as exc:
                raise self._fail("solver.options", str(exc)) from exc
        proximity = self.proximity()  # always watched: the metrics report distances
        try:
            return Controller(
                self.system,
                self.primary(),
                secondary,
                dt=self.spec.dt,
                solver=chosen,
                solver_options=dict(spec.options),
                damping=spec.damping,
                proximity=proximity,
                constraints=self.constraints(velocity_limit, acceleration_limit),
                on_infeasible=spec.infeasible,
                relax_weight=spec.relax_weight,
                fast=fast,
                ramp_in=spec.ramp_in,
                step_budget=spec.step_budget,
            )
        except ValueError as exc:  # the fast step insisted on (fast: true) and unsupported
            raise self._fail("solver.fast" if fast else "solver", str(exc)) from exc

    def _hierarchy_solver(self, secondary: list[SecondaryTask]) -> HierarchySolver:
        """The `HierarchySolver` of the case's ``priority`` list, its names checked."""
        priority = self.spec.priority or []
        names = [task.name for task in secondary]
        for i, name in enumerate(priority):
            if name not in names:
                raise self._fail(
                    f"priority.{i}", f"no enabled secondary task {name!r}; enabled: {names}"
                )
        try:
            return HierarchySolver(priority, self.spec.solver.hierarchy, **self.spec.solver.options)
        except ValueError as exc:
            field = "priority" if "twice" in str(exc) else "solver.options"
            raise self._fail(field, str(exc)) from exc

    def held_object(self) -> HeldObject | None:
        """The box both hands hold (``object:``), checked against the hands at ``q0``."""
        spec = self.spec.object
        if spec is None:
            return None
        grasps = pose_matrix(spec.grasp1), pose_matrix(spec.grasp2)
        start = self.system.relative_pose(self.q0)
        try:
            return held_object(np.array(spec.size), spec.mass, *grasps, start)
        except ValueError as exc:
            raise self._fail("object", str(exc)) from exc

    def check(self) -> None:
        """Build everything once, so that every error surfaces before a run starts."""
        _ = self.q0
        self.controller()
        self.held_object()


class Scenario:
    """A validated scenario file: its cases, each ready to build and run."""

    def __init__(self, path: Path, cases: dict[str, Case]) -> None:
        self.path = path
        self.cases = cases

    @property
    def system(self) -> DualArm:
        """The `DualArm` of the file's first case."""
        return next(iter(self.cases.values())).system

    def case(self, name: str | None = None) -> Case:
        """A case by name (None: the first one)."""
        if name is None:
            return next(iter(self.cases.values()))
        if name not in self.cases:
            raise ScenarioError(f"{self.path}: no case {name!r}; cases: {list(self.cases)}")
        return self.cases[name]


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; every case is checked before this returns."""
    path = Path(path)
    return scenario_from_document(read_document(path), path)


def scenario_from_document(document: Any, path: Path) -> Scenario:
    """Validate a parsed scenario (`path` names it in errors and anchors relative URDF paths)."""
    cases = {
        name: Case(name, spec, path, override)
        for name, (spec, override) in case_specs(document, path).items()
    }
    for case in cases.values():
        case.check()
    return Scenario(path, cases)
