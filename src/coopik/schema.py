"""The YAML scenario schema (pydantic): what a scenario file may say, with defaults.

A file is one experiment: the robots, sensors, obstacles, the task, the secondary tasks, the
hard constraints, the solver, ``dt`` and ``duration``, and named ``cases`` that override any of
these (a case is a partial document deep-merged onto the base one). Units: metres, radians, seconds.
"""

from __future__ import annotations

import itertools
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, model_validator

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class Strict(BaseModel):
    """Base of every schema node: unknown keys are errors (they are usually typos)."""

    model_config = ConfigDict(extra="forbid")


class PoseSpec(Strict):
    """A pose: position (m) and at most one of rpy, quaternion ``[x, y, z, w]``, axis_angle."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Vec3 | None = None
    quaternion: Annotated[list[float], Field(min_length=4, max_length=4)] | None = None
    axis_angle: Vec3 | None = None

    @model_validator(mode="after")
    def _one_orientation(self) -> PoseSpec:
        given = [k for k in ("rpy", "quaternion", "axis_angle") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"give at most one orientation, got {given}")
        return self


class RobotSpec(Strict):
    """One arm: a shipped robot name, ``example-robot-data:<path under robots/>`` or a URDF
    path (relative to the scenario file); ``package_dirs``: folders (relative to the scenario
    file) where its ``package://`` meshes are looked for."""

    urdf: str
    hand: str | None = None
    base: PoseSpec = Field(default_factory=PoseSpec)
    q0: list[float]
    package_dirs: list[str] = Field(default_factory=list)
    tool: PoseSpec | None = None
    """A fixed tool offset in the hand frame; the controlled hand is then ``<hand>_tool``."""


class SystemSpec(Strict):
    """Both arms from one URDF (a dual-arm robot); ``joints``: only these move (None: every
    joint on a hand's path), ``locked``: joints held at their neutral value, ``tools``: per
    hand a fixed tool offset or null."""

    urdf: str
    hands: Annotated[list[str], Field(min_length=2, max_length=2)]
    q0: list[float]
    package_dirs: list[str] = Field(default_factory=list)
    joints: list[str] | None = None
    locked: list[str] = Field(default_factory=list)
    tools: Annotated[list[PoseSpec | None], Field(min_length=2, max_length=2)] = Field(
        default_factory=lambda: [None, None]
    )


class CapsuleSpec(Strict):
    """A sensor capsule on a link: segment ``a``-``b`` in the link frame (m), swept by radius."""

    link: str
    a: Vec3
    b: Vec3
    radius: PositiveFloat


class SensorSpec(Strict):
    """Which links carry proximity sensors.

    ``links``: keep only the URDF capsules of these links (None keeps every URDF capsule);
    ``capsules``: capsules added here (for links without one in the URDF, or to override).
    """

    links: list[str] | None = None
    capsules: list[CapsuleSpec] = Field(default_factory=list)


class SphereSpec(Strict):
    """A sphere obstacle."""

    type: Literal["sphere"]
    center: Vec3
    radius: PositiveFloat


class CapsuleObstacleSpec(Strict):
    """A capsule obstacle: segment ``a``-``b`` (world, m), swept by radius."""

    type: Literal["capsule"]
    a: Vec3
    b: Vec3
    radius: PositiveFloat


class BoxSpec(Strict):
    """A box obstacle: centre, half extents (m) and orientation (rpy, rad)."""

    type: Literal["box"]
    center: Vec3
    half_extents: Vec3
    rpy: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])


class MeshObstacleSpec(Strict):
    """A mesh obstacle: an STL/OBJ/DAE file (relative to the scenario file), placed at
    ``position`` and ``rpy``, scaled by ``scale``; watched as the capsule(s) fitted to it (one,
    or two named ``<name>#0`` and ``<name>#1``), which contain every vertex."""

    type: Literal["mesh"]
    file: str
    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    scale: Vec3 = Field(default_factory=lambda: [1.0, 1.0, 1.0])


ObstacleSpec = Annotated[
    SphereSpec | CapsuleObstacleSpec | BoxSpec | MeshObstacleSpec, Field(discriminator="type")
]


class WaypointSpec(PoseSpec):
    """A waypoint at ``time`` (s); ``current: true`` takes the pose at the start of the run."""

    time: float = Field(ge=0)
    current: bool = False


class GainSpec(Strict):
    """Feedback gains on the pose error (1/s)."""

    position: float = Field(10.0, ge=0)
    orientation: float = Field(10.0, ge=0)


class TrajectorySpec(Strict):
    """Waypoints joined on SE(3), rest-to-rest (times strictly increasing)."""

    waypoints: Annotated[list[WaypointSpec], Field(min_length=1)]
    gain: GainSpec = Field(default_factory=GainSpec)

    @model_validator(mode="after")
    def _increasing(self) -> TrajectorySpec:
        times = [w.time for w in self.waypoints]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"waypoint times must be strictly increasing, got {times}")
        return self


class CooperativeTask(TrajectorySpec):
    """Hand 2's pose in hand 1's frame follows the waypoints (the relative task)."""

    mode: Literal["cooperative"]


class IndependentTaskSpec(Strict):
    """Each hand follows its own world-frame waypoints; the arms keep apart (secondary)."""

    mode: Literal["independent"]
    hand1: TrajectorySpec
    hand2: TrajectorySpec


TaskSpec = Annotated[CooperativeTask | IndependentTaskSpec, Field(discriminator="mode")]


class RampSpec(Strict):
    """A weight rising from 0 at distance ``start`` to ``weight`` at ``full`` (< start)."""

    weight: float = Field(ge=0)
    start: float
    full: float

    @model_validator(mode="after")
    def _ordered(self) -> RampSpec:
        if not self.full < self.start:
            raise ValueError(f"ramp needs full < start, got full={self.full}, start={self.start}")
        return self


Weight = Annotated[float, Field(ge=0)] | RampSpec


class ObstacleTaskSpec(Strict):
    """Obstacle and arm-arm avoidance (paper eq. 4, 10)."""

    enabled: bool = True
    activation_distance: PositiveFloat = 0.15
    gain: float = Field(0.05, ge=0)
    weight: Weight = 1.0
    rows: Literal["point", "normal"] = "point"


class JointLimitTaskSpec(Strict):
    """Joint-limit avoidance (paper eq. 5, 11, 12)."""

    enabled: bool = True
    margin: PositiveFloat = 0.3
    gain: float = Field(0.1, ge=0)
    weight: Weight = 1.0


class HandPoseTaskSpec(Strict):
    """Hold a hand's absolute position and/or orientation (paper eq. 6, 13, 14).

    ``target`` is a world pose; None holds the pose the hand has at the start of the run.
    """

    enabled: bool = True
    hand: Literal[1, 2]
    position: bool = False
    orientation: bool = True
    target: PoseSpec | None = None
    gain: GainSpec = Field(default_factory=GainSpec)
    weight: float = Field(1.0, ge=0)


class SecondarySpec(Strict):
    """The secondary tasks; each can be switched off with ``enabled: false``."""

    obstacles: ObstacleTaskSpec = Field(default_factory=lambda: ObstacleTaskSpec(enabled=False))
    joint_limits: JointLimitTaskSpec = Field(
        default_factory=lambda: JointLimitTaskSpec(enabled=False)
    )
    hand_pose: list[HandPoseTaskSpec] = Field(default_factory=list)


class JointPositionsSpec(Strict):
    """Hard joint position limits over the next step (`coopik.JointPositionLimits`)."""

    enabled: bool = False
    margin: float = Field(0.02, ge=0)
    gain: float = Field(0.5, gt=0, le=1)


class JointVelocitiesSpec(Strict):
    """Hard joint velocity limits, ``scale`` times the URDF's (`coopik.JointVelocityLimits`)."""

    enabled: bool = False
    scale: PositiveFloat = 1.0


class CollisionDampersSpec(Strict):
    """Velocity dampers on the watched pairs (`coopik.CollisionDampers`); distances in m, xi
    in m/s, ``safety_distance < influence_distance``."""

    enabled: bool = False
    influence_distance: PositiveFloat = 0.15
    safety_distance: float = Field(0.01, ge=0)
    xi: PositiveFloat = 0.5

    @model_validator(mode="after")
    def _ordered(self) -> CollisionDampersSpec:
        if not self.safety_distance < self.influence_distance:
            raise ValueError(
                f"safety_distance ({self.safety_distance}) must be below influence_distance "
                f"({self.influence_distance})"
            )
        return self


class ConstraintsSpec(Strict):
    """Hard constraints, all off by default; only QP solvers honour them (the closed forms
    refuse a problem with any)."""

    joint_positions: JointPositionsSpec = Field(default_factory=JointPositionsSpec)
    joint_velocities: JointVelocitiesSpec = Field(default_factory=JointVelocitiesSpec)
    collision_dampers: CollisionDampersSpec = Field(default_factory=CollisionDampersSpec)


class SolverSpec(Strict):
    """The solver (a name from ``coopik.available_solvers()``) and its settings."""

    name: str = "closed-form"
    damping: float = Field(0.0, ge=0)
    hierarchy: Literal["null-space", "qp-cascade"] = "null-space"
    """How a case with a ``priority`` list is solved (`coopik.hierarchy`); ``name`` is then
    unused and ``options`` go to `coopik.hierarchy.solve_hierarchy` (``backend``, ...)."""
    options: dict[str, float | int | str | bool] = Field(default_factory=dict)
    infeasible: Literal["stop", "relax"] = "stop"
    """When the hard constraints and the primary task cannot all hold: ``stop`` ends the run
    at that step, naming the conflicting rows; ``relax`` keeps the hard constraints, makes the
    primary task a soft task of weight ``relax_weight`` and carries on (RELAXED steps)."""
    relax_weight: PositiveFloat = 1e4
    fast: bool = False
    """Take each step with the compiled kernel (`coopik.fast`; needs the ``fast`` extra,
    numba): the same answer to round-off, several times faster. For ``closed-form`` and
    ``daqp-direct`` with the relative task, posture, joint-limit, obstacle and hand-pose tasks
    and no hard constraints; anything else is an error naming what is not supported."""


class ProximitySpec(Strict):
    """Which pairs are watched: sensors against obstacles always, arm against arm if asked;
    ``geometry``: ``capsule`` (fast kernels) or ``mesh`` (exact, coal on the URDF elements,
    meshes by their convex hulls; `coopik.Proximity`)."""

    arm_pairs: bool = True
    geometry: Literal["capsule", "mesh"] = "capsule"


class ScenarioSpec(Strict):
    """A whole experiment (one case of a scenario file, overrides applied)."""

    description: str = ""
    robots: Annotated[list[RobotSpec], Field(min_length=2, max_length=2)] | None = None
    system: SystemSpec | None = None
    sensors: SensorSpec = Field(default_factory=SensorSpec)
    obstacles: dict[str, ObstacleSpec] = Field(default_factory=dict)
    proximity: ProximitySpec = Field(default_factory=ProximitySpec)
    task: TaskSpec
    secondary: SecondarySpec = Field(default_factory=SecondarySpec)
    constraints: ConstraintsSpec = Field(default_factory=ConstraintsSpec)
    solver: SolverSpec = Field(default_factory=SolverSpec)
    priority: list[str] | None = None
    """Strict priorities: secondary task names (``obstacles``, ``joint_limits``,
    ``hand1_orientation``, ...), highest first, each a level below the primary task; the tasks
    not listed share one last level. None: one weighted secondary level (eq. 15)."""
    dt: PositiveFloat
    duration: PositiveFloat

    @model_validator(mode="after")
    def _one_system(self) -> ScenarioSpec:
        if (self.robots is None) == (self.system is None):
            raise ValueError("give exactly one of 'robots' (two URDFs) or 'system' (one URDF)")
        if self.duration < self.dt:
            raise ValueError(f"duration ({self.duration}) must be at least one dt ({self.dt})")
        return self
