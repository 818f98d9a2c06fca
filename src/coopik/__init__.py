"""coopik: on-line joint trajectories for two cooperating robot arms.

The two arms are one redundant system: the primary task moves hand 2 relative to hand 1
(Lewis & Maciejewski's relative Jacobian), and secondary goals (obstacle and joint-limit
avoidance, absolute hand poses) are solved in its null space, in closed form (the paper's
weighted eq. 15) or as a QP. Units: metres, radians, seconds; twists are ``[linear; angular]``.
"""

from . import robots
from .assemble import build_problem
from .constraints import (
    CollisionDampers,
    JointAccelerationLimits,
    JointPositionLimits,
    JointVelocityLimits,
)
from .controller import Controller, FastPathWarning, Record
from .geometry import Box, Capsule, LinkCapsule, Sphere
from .model import Arm, DualArm
from .problem import Solution, SolveStatus, TaskProblem
from .proximity import PairReadings, Proximity
from .results import CaseResult
from .runner import run, run_case
from .scenario import Scenario, ScenarioError, load_scenario
from .solvers import available_solvers, cross_check, make_solver, solve
from .state import StepState
from .stream import Stream, StreamStep
from .tasks import (
    AbsoluteTask,
    HandPose,
    IndependentTask,
    JointLimitAvoidance,
    ObstacleAvoidance,
    Posture,
    Ramp,
    RelativeTask,
)
from .trajectory import PoseTrajectory, offset_pose, pose_from

__version__ = "0.1.0"

__all__ = [
    "AbsoluteTask",
    "Arm",
    "Box",
    "Capsule",
    "CaseResult",
    "CollisionDampers",
    "Controller",
    "DualArm",
    "FastPathWarning",
    "HandPose",
    "IndependentTask",
    "JointAccelerationLimits",
    "JointLimitAvoidance",
    "JointPositionLimits",
    "JointVelocityLimits",
    "LinkCapsule",
    "ObstacleAvoidance",
    "PairReadings",
    "PoseTrajectory",
    "Posture",
    "Proximity",
    "Ramp",
    "Record",
    "RelativeTask",
    "Scenario",
    "ScenarioError",
    "Solution",
    "SolveStatus",
    "Sphere",
    "StepState",
    "Stream",
    "StreamStep",
    "TaskProblem",
    "available_solvers",
    "build_problem",
    "cross_check",
    "load_scenario",
    "make_solver",
    "offset_pose",
    "pose_from",
    "robots",
    "run",
    "run_case",
    "solve",
]
