"""The YAML scenario schema (pydantic): what a scenario file may say, with defaults.

A file is one experiment: the robots, sensors, obstacles, the task, the secondary tasks, the
hard constraints, the solver, ``dt`` and ``duration``, and named ``cases`` that override any of
these (a case is a partial document deep-merged onto the base one). Units: metres, radians, seconds.

Every number must be finite (``.inf`` and ``.nan`` are refused) and within a physical range:
coordinates and angles within `MAX_COORDINATE`, gains within `MAX_GAIN`, weights within
`MAX_WEIGHT`; a value of 1e300 is a typo, not a request, and so is a nonzero one below
`MIN_MAGNITUDE`.
"""

from __future__ import annotations

import itertools
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, field_validator, model_validator

from .problem import DEFAULT_DAMPING

MAX_COORDINATE = 1e3
"""The largest position (m), angle (rad), time (s) or joint value a file may give."""
MAX_GAIN = 1e4
"""The largest feedback gain (1/s): already far beyond ``1 / dt`` for any sane ``dt``."""
MAX_WEIGHT = 1e9
"""The largest task weight or damping."""
MIN_MAGNITUDE = 1e-30
"""The smallest nonzero magnitude of a number in a file (0 itself is fine). Below it the
kinematics' round-off (1e-16 of a value) falls under the 1e-150 a step problem accepts
(`coopik.problem.MAX_MAGNITUDE`): a base 1e-300 m off the origin gave Jacobian entries of
5e-312, so no step could be posed."""
MAX_PATH = 1024
"""The longest URDF path (characters)."""

Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Vec3 = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Length = Annotated[float, Field(gt=0, le=MAX_COORDINATE)]
Gain = Annotated[float, Field(ge=0, le=MAX_GAIN)]
NonNegativeWeight = Annotated[float, Field(ge=0, le=MAX_WEIGHT)]
UrdfPath = Annotated[str, Field(min_length=1, max_length=MAX_PATH)]
Name = Annotated[str, Field(min_length=1, max_length=200)]
"""A link, frame or task name."""
JointValues = Annotated[list[Coordinate], Field(max_length=1000)]


class Strict(BaseModel):
    """Base of every schema node: unknown keys are errors (they are usually typos), and
    numbers must be finite."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _no_vanishing_numbers(cls, value: object) -> object:
        """Refuse a nonzero number below `MIN_MAGNITUDE` (in a list or mapping too)."""
        _check_magnitudes(value)
        return value


def _check_magnitudes(value: object) -> None:
    """ValueError for a float (not a bool) with ``0 < |x| < MIN_MAGNITUDE`` in `value`."""
    if isinstance(value, float):
        if value != 0.0 and abs(value) < MIN_MAGNITUDE:
            raise ValueError(f"{value:g} is nonzero but below {MIN_MAGNITUDE:g}: write 0")
    elif isinstance(value, (list, tuple)):
        for item in value:
            _check_magnitudes(item)
    elif isinstance(value, dict):
        for item in value.values():
            _check_magnitudes(item)


class PoseSpec(Strict):
    """A pose: position (m) and at most one of rpy, quaternion ``[x, y, z, w]``, axis_angle."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    """The origin. Unit: m."""
    rpy: Vec3 | None = None
    """The orientation as roll, pitch, yaw, URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``; no
    orientation given: no rotation. Unit: rad."""
    quaternion: Annotated[list[Coordinate], Field(min_length=4, max_length=4)] | None = None
    """The orientation as a unit quaternion ``[x, y, z, w]``."""
    axis_angle: Vec3 | None = None
    """The orientation as a rotation vector: the unit axis times the angle. Unit: rad."""

    @model_validator(mode="after")
    def _one_orientation(self) -> PoseSpec:
        given = [k for k in ("rpy", "quaternion", "axis_angle") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"give at most one orientation, got {given}")
        return self


class RobotSpec(Strict):
    """One arm: a shipped robot name, ``example-robot-data:<path under robots/>``,
    ``installed:<python package>/<path>`` or a URDF
    path (relative to the scenario file); ``package_dirs``: folders (relative to the scenario
    file) where its ``package://`` meshes are looked for."""

    urdf: UrdfPath
    """A shipped robot (``panda``, ``iiwa14``), ``example-robot-data:<path under robots/>`` (or
    ``:ur5``, ``:panda``, ``:xarm7``, ``:kinova``), ``installed:<python package>/<path>`` (a URDF
    inside an installed package: ``installed:franky_sim/assets/fr3.urdf``) or a URDF path
    relative to the scenario file."""
    hand: Name | None = None
    """The hand frame; None: the shipped or example robot's tool frame."""
    base: PoseSpec = Field(default_factory=PoseSpec)
    """The robot's base placement in the world."""
    q0: JointValues
    """The start configuration, one value per moving joint in the URDF's order. Unit: rad (m for a
    prismatic joint)."""
    package_dirs: Annotated[list[UrdfPath], Field(max_length=100)] = Field(default_factory=list)
    """Folders (relative to the scenario file) where its ``package://`` meshes are looked for."""
    tool: PoseSpec | None = None
    """A fixed tool offset in the hand frame; the controlled hand is then ``<hand>_tool``."""


class SystemSpec(Strict):
    """Both arms from one URDF (a dual-arm robot); ``joints``: only these move (None: every
    joint on a hand's path), ``locked``: joints held at their neutral value, ``tools``: per
    hand a fixed tool offset or null."""

    urdf: UrdfPath
    """The URDF holding both arms: a path relative to the scenario file, or
    ``example-robot-data:<path under robots/>``."""
    hands: Annotated[list[Name], Field(min_length=2, max_length=2)]
    """The two hand frames, hand 1's first."""
    q0: JointValues
    """The start configuration of the moving joints, in pinocchio's tree order. Unit: rad (m for a
    prismatic joint)."""
    package_dirs: Annotated[list[UrdfPath], Field(max_length=100)] = Field(default_factory=list)
    """Folders (relative to the scenario file) where its ``package://`` meshes are looked for."""
    joints: Annotated[list[Name], Field(max_length=1000)] | None = None
    """Only these joints move; None: every joint on a hand's path."""
    locked: Annotated[list[Name], Field(max_length=1000)] = Field(default_factory=list)
    """Joints held at their neutral value."""
    tools: Annotated[list[PoseSpec | None], Field(min_length=2, max_length=2)] = Field(
        default_factory=lambda: [None, None]
    )
    """Per hand, a fixed tool offset in the hand frame, or null."""


class CapsuleSpec(Strict):
    """A sensor capsule on a link: segment ``a``-``b`` in the link frame (m), swept by radius."""

    link: Name
    """The link that carries the capsule."""
    a: Vec3
    """One end of the segment, in the link frame. Unit: m."""
    b: Vec3
    """The other end of the segment, in the link frame. Unit: m."""
    radius: Length
    """The radius swept around the segment. Unit: m."""


class SensorSpec(Strict):
    """Which links carry proximity sensors.

    ``links``: keep only the URDF capsules of these links (at least one; None keeps every URDF
    capsule);
    ``capsules``: capsules added here (for links without one in the URDF, or to override).
    """

    links: Annotated[list[Name], Field(min_length=1, max_length=1000)] | None = None
    """Keep only the URDF capsules of these links; None keeps every URDF capsule."""
    capsules: list[CapsuleSpec] = Field(default_factory=list)
    """Capsules added here, for links without one in the URDF or to override one."""


class SphereSpec(Strict):
    """A sphere obstacle."""

    type: Literal["sphere"]
    """Says which obstacle this is."""
    center: Vec3
    """The centre, in the world. Unit: m."""
    radius: Length
    """The radius. Unit: m."""


class CapsuleObstacleSpec(Strict):
    """A capsule obstacle: segment ``a``-``b`` (world, m), swept by radius."""

    type: Literal["capsule"]
    """Says which obstacle this is."""
    a: Vec3
    """One end of the segment, in the world. Unit: m."""
    b: Vec3
    """The other end of the segment, in the world. Unit: m."""
    radius: Length
    """The radius swept around the segment. Unit: m."""


class BoxSpec(Strict):
    """A box obstacle: centre, half extents (m) and orientation (rpy, rad)."""

    type: Literal["box"]
    """Says which obstacle this is."""
    center: Vec3
    """The centre, in the world. Unit: m."""
    half_extents: Annotated[list[Length], Field(min_length=3, max_length=3)]
    """Half the edge lengths, along the box's own axes. Unit: m."""
    rpy: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    """The box's orientation (roll, pitch, yaw). Unit: rad."""


class MeshObstacleSpec(Strict):
    """A mesh obstacle: an STL/OBJ/DAE file (relative to the scenario file), placed at
    ``position`` and ``rpy``, scaled by ``scale``; watched as the capsule(s) fitted to it (one,
    or two named ``<name>#0`` and ``<name>#1``), which contain every vertex."""

    type: Literal["mesh"]
    """Says which obstacle this is."""
    file: UrdfPath
    """An STL, OBJ or DAE file, relative to the scenario file."""
    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Where the mesh's origin is placed, in the world. Unit: m."""
    rpy: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    """The mesh's orientation (roll, pitch, yaw). Unit: rad."""
    scale: Annotated[list[Length], Field(min_length=3, max_length=3)] = Field(
        default_factory=lambda: [1.0, 1.0, 1.0]
    )
    """Factors on the mesh's x, y and z coordinates."""


ObstacleSpec = Annotated[
    SphereSpec | CapsuleObstacleSpec | BoxSpec | MeshObstacleSpec, Field(discriminator="type")
]


class WaypointSpec(PoseSpec):
    """A waypoint at ``time`` (s); ``current: true`` takes the pose at the start of the run."""

    time: float = Field(ge=0, le=MAX_COORDINATE)
    """When the pose is reached, from the start of the run. Unit: s."""
    current: bool = False
    """Take the pose at the start of the run instead of the one given here."""


class OffsetSpec(PoseSpec):
    """A relative-task waypoint given as a move (`coopik.offset_pose`): hand 2's position moves
    by ``position`` (m) and hand 2 turns about its own origin by the orientation given (``rpy``,
    ``quaternion`` or ``axis_angle``), both in hand 1's axes (``frame: hand1``) or in the world's
    (``frame: world``, with hand 1's orientation at the start); ``from: start`` moves the
    relative pose the run starts from, ``from: previous`` the previous waypoint's."""

    frame: Literal["hand1", "world"] = "hand1"
    from_: Literal["start", "previous"] = Field("start", alias="from")


class RelativeWaypointSpec(WaypointSpec):
    """A relative-task waypoint at ``time`` (s): hand 2's pose in hand 1's frame, the pose at
    the start (``current: true``), or an ``offset`` from the start or the previous waypoint."""

    offset: OffsetSpec | None = None

    @model_validator(mode="after")
    def _pose_or_offset(self) -> RelativeWaypointSpec:
        pose = {"position", "rpy", "quaternion", "axis_angle", "current"} & self.model_fields_set
        if self.offset is not None and pose:
            raise ValueError(f"give either an offset or a pose, got offset and {sorted(pose)}")
        return self


class GainSpec(Strict):
    """Feedback gains on the pose error (1/s)."""

    position: Gain = 10.0
    """The feedback gain on the position error. Unit: 1/s."""
    orientation: Gain = 10.0
    """The feedback gain on the orientation error. Unit: 1/s."""


class TrajectorySpec(Strict):
    """Waypoints joined on SE(3), rest-to-rest (times strictly increasing)."""

    waypoints: Annotated[list[WaypointSpec], Field(min_length=1)]
    """The poses to pass through, joined rest-to-rest on SE(3), times strictly increasing."""
    gain: GainSpec = Field(default_factory=GainSpec)
    """Feedback gains on the pose error."""

    @model_validator(mode="after")
    def _increasing(self) -> TrajectorySpec:
        times = [w.time for w in self.waypoints]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"waypoint times must be strictly increasing, got {times}")
        return self


class CooperativeTask(TrajectorySpec):
    """Hand 2's pose in hand 1's frame follows the waypoints (the relative task)."""

    mode: Literal["cooperative"]
    """Says which task this is."""
    waypoints: Annotated[list[RelativeWaypointSpec], Field(min_length=1)]
    """Hand 2's poses in hand 1's frame over time: given, ``current`` or an ``offset``."""


class IndependentTaskSpec(Strict):
    """Each hand follows its own world-frame waypoints; the arms keep apart (secondary)."""

    mode: Literal["independent"]
    """Says which task this is."""
    hand1: TrajectorySpec
    """Hand 1's world-frame waypoints."""
    hand2: TrajectorySpec
    """Hand 2's world-frame waypoints."""


TaskSpec = Annotated[CooperativeTask | IndependentTaskSpec, Field(discriminator="mode")]


class RampSpec(Strict):
    """A weight rising from 0 at distance ``start`` to ``weight`` at ``full`` (< start)."""

    weight: NonNegativeWeight
    """The weight from distance ``full`` down."""
    start: Coordinate
    """The distance at which the weight starts rising from 0. Unit: m (obstacle distance) or rad
    (joint margin)."""
    full: Coordinate
    """The distance at which it reaches ``weight``. Unit: m (obstacle distance) or rad (joint
    margin)."""

    @model_validator(mode="after")
    def _ordered(self) -> RampSpec:
        if not self.full < self.start:
            raise ValueError(f"ramp needs full < start, got full={self.full}, start={self.start}")
        return self


Weight = NonNegativeWeight | RampSpec


class ObstacleTaskSpec(Strict):
    """Obstacle and arm-arm avoidance (paper eq. 4, 10)."""

    enabled: bool = True
    """Whether the task runs (giving the section switches it on)."""
    activation_distance: Length = 0.15
    """Pairs closer than this are pushed apart. Unit: m."""
    gain: Gain = 0.05
    """The scale of the push-away speed ``gain (activation_distance / d - 1)``. Unit: m/s."""
    weight: Weight = 1.0
    """The rows' weight in ``Q``: a number, or a ramp over the pair distance."""
    rows: Literal["point", "normal"] = "point"
    """``point``: the paper's three rows per pair (the closest point's velocity); ``normal``: one
    row along the normal, leaving tangential motion free."""


class JointLimitTaskSpec(Strict):
    """Joint-limit avoidance (paper eq. 5, 11, 12)."""

    enabled: bool = True
    """Whether the task runs (giving the section switches it on)."""
    margin: Length = 0.3
    """Joints closer than this to a limit are pushed towards the middle of their range. Unit: rad
    (m for a prismatic joint)."""
    gain: Gain = 0.1
    """The scale of the push ``gain / d`` at a distance ``d`` from the limit. Unit: rad^2/s."""
    weight: Weight = 1.0
    """The rows' weight in ``Q``: a number, or a ramp over the joint margin."""


class HandPoseTaskSpec(Strict):
    """Hold a hand's absolute position and/or orientation (paper eq. 6, 13, 14).

    ``target`` is a world pose; None holds the pose the hand has at the start of the run.
    """

    enabled: bool = True
    """Whether the task runs."""
    hand: Literal[1, 2]
    """Which hand: 1 or 2."""
    position: bool = False
    """Hold the hand's position."""
    orientation: bool = True
    """Hold the hand's orientation."""
    target: PoseSpec | None = None
    """The world pose to hold; None: the pose the hand has at the start of the run."""
    gain: GainSpec = Field(default_factory=GainSpec)
    """Feedback gains on the pose error."""
    weight: NonNegativeWeight = 1.0
    """The rows' weight in ``Q``."""


class AbsoluteTaskSpec(TrajectorySpec):
    """The absolute pose (the frame halfway between the hands, `coopik.AbsoluteTask`) follows
    world waypoints; ``current: true`` takes its pose at the start of the run."""

    enabled: bool = True
    """Whether the task runs."""
    position: bool = True
    """Move the absolute frame's position."""
    orientation: bool = True
    """Move the absolute frame's orientation."""
    weight: NonNegativeWeight = 1.0
    """The rows' weight in ``Q``."""


class SecondarySpec(Strict):
    """The secondary tasks; each can be switched off with ``enabled: false``."""

    obstacles: ObstacleTaskSpec = Field(default_factory=lambda: ObstacleTaskSpec(enabled=False))
    """Obstacle and arm-arm avoidance; off unless the section is given."""
    joint_limits: JointLimitTaskSpec = Field(
        default_factory=lambda: JointLimitTaskSpec(enabled=False)
    )
    """Joint-limit avoidance; off unless the section is given."""
    hand_pose: list[HandPoseTaskSpec] = Field(default_factory=list)
    """Absolute hand pose tasks, any number."""
    absolute: AbsoluteTaskSpec | None = None
    """The held object's path (`coopik.AbsoluteTask`, named ``absolute`` in ``priority``)."""


class JointPositionsSpec(Strict):
    """Hard joint position limits over the next step (`coopik.JointPositionLimits`)."""

    enabled: bool = False
    """Whether the limits are rows of the QP."""
    margin: float = Field(0.02, ge=0, le=MAX_COORDINATE)
    """How far inside each URDF limit the bound lies. Unit: rad (m for a prismatic joint)."""
    gain: float = Field(0.5, gt=0, le=1)
    """The fraction of its remaining distance to the margin a joint may cover in one step."""
    braking: float = Field(0.0, ge=0, le=1)
    """The fraction of the acceleration limit a joint may use to stop at the margin (0: off)."""


class JointVelocitiesSpec(Strict):
    """Hard joint velocity limits, ``scale`` times the URDF's (`coopik.JointVelocityLimits`)."""

    enabled: bool = False
    """Whether the limits are rows of the QP."""
    scale: Annotated[float, Field(gt=0, le=MAX_GAIN)] = 1.0
    """The factor on the URDF's velocity limits."""


class JointAccelerationsSpec(Strict):
    """Hard joint acceleration limits, ``scale`` times the robots' published figures
    (`coopik.JointAccelerationLimits`): ``|qdot - qdot_prev| <= scale a_max dt``."""

    enabled: bool = False
    """Whether the limits are rows of the QP."""
    scale: Annotated[float, Field(gt=0, le=MAX_GAIN)] = 1.0
    """The factor on the published acceleration limits (`coopik.robots.acceleration`)."""


class CollisionDampersSpec(Strict):
    """Velocity dampers on the watched pairs (`coopik.CollisionDampers`); distances in m, xi
    in m/s, ``safety_distance < influence_distance``."""

    enabled: bool = False
    """Whether the dampers are rows of the QP."""
    influence_distance: Length = 0.15
    """Pairs closer than this get a damper row. Unit: m."""
    safety_distance: float = Field(0.01, ge=0, le=MAX_COORDINATE)
    """The distance no watched pair may come below. Unit: m."""
    xi: Annotated[float, Field(gt=0, le=MAX_GAIN)] = 0.5
    """How fast a pair may approach, scaled by its distance to the safety distance. Unit: m/s."""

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
    """Hard joint position limits."""
    joint_velocities: JointVelocitiesSpec = Field(default_factory=JointVelocitiesSpec)
    """Hard joint velocity limits."""
    joint_accelerations: JointAccelerationsSpec = Field(default_factory=JointAccelerationsSpec)
    """Hard joint acceleration limits."""
    collision_dampers: CollisionDampersSpec = Field(default_factory=CollisionDampersSpec)
    """Velocity dampers on the watched pairs."""


class SolverSpec(Strict):
    """The solver (a name from ``coopik.available_solvers()``) and its settings."""

    name: str = "closed-form"
    """A solver name from ``coopik.available_solvers()`` (``coopik solvers`` lists them)."""
    damping: NonNegativeWeight = DEFAULT_DAMPING
    """The damping ``lambda`` of the step problem (``1/2 lambda^2 ||qdot||^2`` in its cost): the
    weight of ``||qdot||`` against the secondary rows; why this default:
    `coopik.problem.DEFAULT_DAMPING` (0: the paper's undamped eq. 15)."""
    hierarchy: Literal["null-space", "qp-cascade"] = "null-space"
    """How a case with a ``priority`` list is solved (`coopik.solvers.hierarchy`); ``name`` is then
    unused and ``options`` go to `coopik.solvers.hierarchy.solve_hierarchy` (``backend``, ...)."""
    options: Annotated[
        dict[Annotated[str, Field(max_length=64)], float | int | str | bool],
        Field(max_length=32),
    ] = Field(default_factory=dict)
    """Keyword options of the solver's constructor (`coopik.make_solver`); each is checked
    against what the solver accepts when the file is loaded."""
    infeasible: Literal["stop", "relax"] = "stop"
    """When the hard constraints and the primary task cannot all hold: ``stop`` ends the run
    at that step, naming the conflicting rows; ``relax`` keeps the hard constraints, makes the
    primary task a soft task of weight ``relax_weight`` and carries on (RELAXED steps)."""
    relax_weight: Annotated[float, Field(gt=0, le=MAX_WEIGHT)] = 1e4
    """The primary task's weight in a relaxed step (``infeasible: relax``)."""
    ramp_in: Annotated[float, Field(ge=0, le=1e3)] = 0.25
    """Seconds over which every secondary target ramps in from zero at the start of a run
    (`coopik.Controller`'s ``ramp_in``), so a run from rest starts without a velocity jump
    even where secondary rows are active at t = 0; 0 turns the ramp off. Unit: s."""
    step_budget: Annotated[float, Field(gt=0, le=60)] | None = None
    """Seconds one whole control step may take (`coopik.Controller`'s ``step_budget``; none by
    default): the solve gets what remains, a step with nothing left is ``over_budget`` and
    ``metrics.json`` counts the steps over it (``over_budget_steps``). Unit: s."""
    fast: bool | None = None
    """Take each step with the compiled kernel (`coopik.fast`, numba): the same answer to
    round-off, several times faster. It compiles ``closed-form`` (its singularity options
    included) and ``daqp-direct`` with the relative task or independent operation, posture,
    joint-limit, obstacle and hand-pose tasks, and with ``daqp-direct`` the joint position,
    velocity and acceleration limits and the collision dampers. Unset (the default): compiled
    whenever it can be, else the reference step, the metrics' ``fast_declined`` saying why;
    ``true``: anything not compiled (the hierarchy) is an error naming it; ``false``: the
    reference step (for debugging)."""


class ProximitySpec(Strict):
    """Which pairs are watched: sensors against obstacles always, arm against arm if asked;
    ``geometry``: ``auto`` (capsules, the loose fits exact), ``capsule`` (fast kernels) or
    ``mesh`` (exact, coal on the URDF elements, meshes by their convex hulls;
    `coopik.Proximity`)."""

    arm_pairs: bool = True
    """Watch arm-against-arm pairs too (sensors against obstacles are always watched)."""
    geometry: Literal["auto", "capsule", "mesh"] = "auto"
    """``auto``: the capsules, except the pairs of links whose fit stayed loose (`exact_above`),
    measured exactly; ``capsule``: the fast capsule kernels on every link (the compiled step
    runs it; loose links too unless `exact_above` is set); ``mesh``: exact, coal on the URDF
    elements (the compiled step refuses it)."""
    self_collision: bool = False
    """Also watch each arm's links against each other (at least two joints apart) and against
    the rest of its robot (`coopik.selfcollision`). Off by default: the shipped scenarios'
    results stay those of arm-against-arm and obstacle pairs."""
    srdf: Annotated[list[UrdfPath], Field(max_length=10)] | None = None
    """SRDF files (relative to the scenario file) whose ``<disable_collisions>`` pairs are not
    watched as self pairs; None: the SRDF found beside each URDF, else the automatic collision
    matrix; ``[]``: the matrix."""
    exact_above: Annotated[float, Field(gt=0, le=10)] | None = None
    """Every pair of a link whose fitted shape's worst slack (`coopik.fitting`: how far the
    capsules' surface gets from the element) exceeds this is measured exactly (coal on the URDF
    elements) instead of by its capsules; the compiled step then declines (``fast_declined``
    names the pairs). None: with ``geometry: auto``, `coopik.fitting.SLACK_TARGET` (0.02), the
    links whose fit stayed loose (`coopik inspect` marks them ``exact``); with ``capsule``,
    none. Unit: m."""
    allow_start_contact: bool = False
    """A watched pair in contact at ``q0`` on the meshes (coal, exact) is an error unless this
    is true; a pair in contact only through the fitted capsules is measured exactly for the
    run either way (with a warning)."""


class ObjectSpec(Strict):
    """A box held by both hands, for the physics check (`coopik.sim`).

    ``grasp1`` and ``grasp2`` are the object's pose in hand 1's and hand 2's frames; they must
    agree with the relative pose of the hands at the start.
    """

    size: Annotated[list[Length], Field(min_length=3, max_length=3)]
    """Full edge lengths. Unit: m."""
    mass: Annotated[float, Field(gt=0, le=1e4)]
    """The box's mass. Unit: kg."""
    grasp1: PoseSpec
    """The object's pose in hand 1's frame."""
    grasp2: PoseSpec
    """The object's pose in hand 2's frame."""


class RealtimeSpec(Strict):
    """Real-time settings for ``coopik drive``'s loop (`coopik.drive.realtime`), each asked for
    and, where the process may not, named once in a warning and left out."""

    priority: Annotated[int, Field(ge=1, le=99)] = 10
    """The loop's ``SCHED_FIFO`` priority."""
    cpu: Annotated[int, Field(ge=0, le=4095)] | None = None
    """The core the loop is pinned to (None: the last one the process may use)."""
    lock_memory: bool = True
    """Lock the process's memory (``mlockall``): no page fault inside a step."""
    cpu_awake: bool = True
    """Keep the CPUs out of their idle states while the loop runs (``/dev/cpu_dma_latency`` held
    at 0, as ``cyclictest`` does): a sleeping loop wakes in microseconds; every CPU polls."""


class DriveSpec(Strict):
    """How ``coopik drive`` runs the loop on the arms (`coopik.drive.loop`)."""

    late_steps: Annotated[int, Field(ge=0)] = 0
    """Deadline misses let pass (a step longer than ``dt``); one more ends in the controlled
    stop (``stopped_because: late_step``)."""
    spin: Annotated[float, Field(ge=0, le=1)] = 2e-4
    """The least time the sleep ends before the rehearsal (or the period's start), spun
    instead; more when the recent wake-ups were later (`coopik.drive.clock`). Unit: s."""
    rehearse: bool = True
    """Just before each paced period, run the step once at the last state and discard it
    (it starts twice the recent step time before the period): the step that counts then finds
    its caches warm (``benchmarks/drive.py``)."""
    realtime: RealtimeSpec | None = None
    """Real-time settings (``coopik drive --realtime`` asks for them too, with the defaults
    where this is unset); None: none."""


class ScenarioSpec(Strict):
    """A whole experiment (one case of a scenario file, overrides applied)."""

    description: str = ""
    """Free text saying what the experiment is for."""
    robots: Annotated[list[RobotSpec], Field(min_length=2, max_length=2)] | None = None
    """The two arms, one URDF each (give this or ``system``)."""
    system: SystemSpec | None = None
    """Both arms from one URDF (give this or ``robots``)."""
    sensors: SensorSpec = Field(default_factory=SensorSpec)
    """Which links carry proximity sensors."""
    obstacles: dict[str, ObstacleSpec] = Field(default_factory=dict)
    """Obstacles, by a name of your choosing."""
    proximity: ProximitySpec = Field(default_factory=ProximitySpec)
    """Which pairs are watched."""
    task: TaskSpec
    """The primary task."""
    secondary: SecondarySpec = Field(default_factory=SecondarySpec)
    """The secondary tasks."""
    constraints: ConstraintsSpec = Field(default_factory=ConstraintsSpec)
    """Hard constraints (QP solvers only)."""
    solver: SolverSpec = Field(default_factory=SolverSpec)
    """The solver and its settings."""
    priority: Annotated[list[Name], Field(max_length=100)] | None = None
    """Strict priorities: secondary task names (``obstacles``, ``joint_limits``,
    ``hand1_orientation``, ...), highest first, each a level below the primary task; the tasks
    not listed share one last level. None: one weighted secondary level (eq. 15)."""
    dt: PositiveFloat
    """The control period. Unit: s."""
    duration: PositiveFloat
    """With ``dt`` this fixes the number of steps, ``round(duration / dt)``; more than
    `coopik.runner.MAX_STEPS` is refused unless allowed (``coopik run --max-steps``). Unit:
    s."""
    object: ObjectSpec | None = None
    """A box held by both hands (only the physics check, ``coopik sim``, reads it)."""
    drive: DriveSpec = Field(default_factory=DriveSpec)
    """How ``coopik drive`` runs on the arms (``coopik run`` ignores it)."""

    @model_validator(mode="after")
    def _one_system(self) -> ScenarioSpec:
        if (self.robots is None) == (self.system is None):
            raise ValueError("give exactly one of 'robots' (two URDFs) or 'system' (one URDF)")
        if self.duration < self.dt:
            raise ValueError(f"duration ({self.duration}) must be at least one dt ({self.dt})")
        return self
