"""Scenario files: load and validate YAML, build the system and tasks, run cases.

``load_scenario(path)`` reads a file with ``yaml.safe_load``, splits off its ``cases`` (each a
partial document deep-merged onto the base one) and validates every case against
`coopik.schema.ScenarioSpec` before anything runs. Any problem raises `ScenarioError`, whose
message names the file, the field path and what was expected.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml
from pydantic import ValidationError

from . import robots
from .constraints import CollisionDampers, Constraint, JointPositionLimits, JointVelocityLimits
from .controller import Controller
from .geometry import Box, Capsule, LinkCapsule, Sphere
from .hierarchy import HierarchySolver
from .model import Arm, DualArm
from .packages import EXAMPLE_ROBOT_PREFIX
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
from .shapes import mesh_file_fit
from .solvers import Solver, available_solvers
from .tasks import (
    HandPose,
    IndependentTask,
    JointLimitAvoidance,
    ObstacleAvoidance,
    Ramp,
    RelativeTask,
    constant_target,
)
from .tasks.base import PrimaryTask, SecondaryTask, Weight
from .trajectory import PoseTrajectory, pose_from

BASE_CASE = "base"
"""The name of the one case of a file that has no ``cases``."""


class ScenarioError(ValueError):
    """A scenario file that cannot be run: the message says where and why."""


def _deep_merge(base: dict, override: dict) -> dict:
    """`base` with `override` merged in: mappings merge key by key, anything else replaces."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _format_validation(path: Path, case: str | None, error: ValidationError) -> str:
    where = f"{path}" + (f" (case {case!r})" if case is not None else "")
    lines = [f"{where}: {error.error_count()} problem(s) in the scenario"]
    for e in error.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "<top level>"
        lines.append(f"  {loc}: {e['msg']}" + (f" (got {e['input']!r})" if "input" in e else ""))
    return "\n".join(lines)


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

    def _resolve(self, urdf: str) -> str:
        if urdf in robots.names() or urdf.startswith(EXAMPLE_ROBOT_PREFIX):
            return urdf
        path = Path(urdf)
        return str(path if path.is_absolute() else (self.source.parent / path).resolve())

    def _dirs(self, spec: RobotSpec | SystemSpec) -> list[str]:
        """A robot's ``package_dirs``, relative ones read from the scenario file's folder."""
        return [str((self.source.parent / d).resolve()) for d in spec.package_dirs]

    def _fail(self, field: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.source} (case {self.name!r}): {field}: {message}")

    @cached_property
    def system(self) -> DualArm:
        """The `DualArm` the case describes."""
        spec = self.spec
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
        except (ValueError, FileNotFoundError) as exc:
            field = "robots" if spec.robots is not None else "system"
            raise self._fail(field, str(exc)) from exc

    @cached_property
    def q0(self) -> np.ndarray:
        """The initial configuration: the robots' ``q0`` in order."""
        spec = self.spec
        if spec.robots is not None:
            q0 = [x for robot in spec.robots for x in robot.q0]
        else:
            assert spec.system is not None  # the schema requires one of the two
            q0 = spec.system.q0
        if len(q0) != self.system.nq:
            raise self._fail(
                "q0",
                f"has {len(q0)} values, the system has {self.system.nq} joints "
                f"{list(self.system.joint_names)}",
            )
        return np.array(q0, dtype=float)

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
        """The watched pairs; none while avoidance or dampers are on is an error (blindness)."""
        spec = self.spec.proximity
        proximity = Proximity(
            self.system, self.sensors(), self.obstacles(), spec.arm_pairs, spec.geometry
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
        return proximity

    def _trajectory(self, spec: TrajectorySpec, current: np.ndarray, field: str) -> PoseTrajectory:
        poses = [current if w.current else pose_matrix(w) for w in spec.waypoints]
        try:
            return PoseTrajectory(poses, [w.time for w in spec.waypoints])
        except ValueError as exc:
            raise self._fail(field, str(exc)) from exc

    def primary(self) -> PrimaryTask:
        """The primary task, with ``current`` waypoints taken at ``q0``."""
        task = self.spec.task
        system = self.system
        system.update(self.q0)
        if task.mode == "cooperative":
            trajectory = self._trajectory(task, system.relative_pose(), "task.waypoints")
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
            out.append(ObstacleAvoidance(o.activation_distance, o.gain, _weight(o.weight), o.rows))
        if spec.joint_limits.enabled:
            j = spec.joint_limits
            out.append(JointLimitAvoidance(j.margin, j.gain, _weight(j.weight)))
        system = self.system
        system.update(self.q0)
        for h in spec.hand_pose:
            if not h.enabled:
                continue
            start = system.hand_poses()[h.hand - 1]
            target = start if h.target is None else pose_matrix(h.target)
            out.append(
                HandPose(
                    h.hand,
                    constant_target(target),
                    h.position,
                    h.orientation,
                    h.gain.position,
                    h.gain.orientation,
                    h.weight,
                )
            )
        return out

    def constraints(self) -> list[Constraint]:
        """The enabled hard constraints."""
        spec = self.spec.constraints
        out: list[Constraint] = []
        if spec.joint_positions.enabled:
            p = spec.joint_positions
            out.append(JointPositionLimits(self.spec.dt, p.margin, p.gain))
        if spec.joint_velocities.enabled:
            out.append(JointVelocityLimits(spec.joint_velocities.scale))
        if spec.collision_dampers.enabled:
            c = spec.collision_dampers
            out.append(CollisionDampers(c.influence_distance, c.safety_distance, c.xi))
        return out

    def controller(self, solver: str | None = None, fast: bool | None = None) -> Controller:
        """The controller for this case (`solver` overrides the file's, and its ``priority``:
        the case is then solved flat by that solver). `fast` overrides ``solver.fast``, which
        applies only to the file's own solver."""
        spec = self.spec.solver
        if fast is None:
            fast = spec.fast and solver is None
        secondary = self.secondary()
        chosen: str | Solver = solver or spec.name
        if solver is None and self.spec.priority is not None:
            chosen = self._hierarchy_solver(secondary)
        elif chosen not in available_solvers():
            raise self._fail(
                "solver.name", f"unknown solver {chosen!r}; available: {available_solvers()}"
            )
        try:
            return Controller(
                self.system,
                self.primary(),
                secondary,
                dt=self.spec.dt,
                solver=chosen,
                solver_options=dict(spec.options),
                damping=spec.damping,
                proximity=self.proximity(),  # always watched: the metrics report distances
                constraints=self.constraints(),
                on_infeasible=spec.infeasible,
                relax_weight=spec.relax_weight,
                fast=fast,
            )
        except (ImportError, ValueError) as exc:  # the fast step: no numba, or unsupported
            if not fast:
                raise
            raise self._fail("solver.fast", str(exc)) from exc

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

    def check(self) -> None:
        """Build everything once, so that every error surfaces before a run starts."""
        _ = self.q0
        self.controller()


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
    try:
        document: Any = yaml.safe_load(path.read_text())
    except FileNotFoundError as exc:
        raise ScenarioError(f"{path}: no such scenario file") from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {exc}") from exc
    return scenario_from_document(document, path)


def scenario_from_document(document: Any, path: Path) -> Scenario:
    """Validate a parsed scenario (`path` names it in errors and anchors relative URDF paths)."""
    if not isinstance(document, dict):
        raise ScenarioError(f"{path}: a scenario must be a mapping, got {type(document).__name__}")
    document = dict(document)
    overrides = document.pop("cases", None) or {BASE_CASE: {}}
    if not isinstance(overrides, dict):
        raise ScenarioError(f"{path}: cases: must map case names to overrides")
    cases: dict[str, Case] = {}
    for name, override in overrides.items():
        if not isinstance(override, dict):
            raise ScenarioError(f"{path}: cases.{name}: must be a mapping of overrides")
        merged = _deep_merge(document, override)
        try:
            spec = ScenarioSpec.model_validate(merged)
        except ValidationError as exc:
            raise ScenarioError(_format_validation(path, str(name), exc)) from exc
        cases[str(name)] = Case(str(name), spec, path)
    for case in cases.values():
        case.check()
    return Scenario(path, cases)
