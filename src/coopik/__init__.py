"""coopik: on-line joint trajectories for two cooperating robot arms.

The two arms are one redundant system: the primary task moves hand 2 relative to hand 1
(Lewis & Maciejewski's relative Jacobian), and secondary goals (obstacle and joint-limit
avoidance, absolute hand poses) are solved in its null space, in closed form (the paper's
weighted eq. 15) or as a QP. Units: metres, radians, seconds; twists are ``[linear; angular]``.

``import coopik`` is quick: each public name is imported from its module on first use (a
module-level ``__getattr__``), so the command line, or a script that needs one class, does not
pay for pinocchio, numba and scipy before it uses them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what the lazy names are, for type checkers and editors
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

_HOMES = {
    ".assemble": ("build_problem",),
    ".constraints": (
        "CollisionDampers",
        "JointAccelerationLimits",
        "JointPositionLimits",
        "JointVelocityLimits",
    ),
    ".controller": ("Controller", "FastPathWarning", "Record"),
    ".geometry": ("Box", "Capsule", "LinkCapsule", "Sphere"),
    ".model": ("Arm", "DualArm"),
    ".problem": ("Solution", "SolveStatus", "TaskProblem"),
    ".proximity": ("PairReadings", "Proximity"),
    ".results": ("CaseResult",),
    ".runner": ("run", "run_case"),
    ".scenario": ("Scenario", "load_scenario"),
    ".documents": ("ScenarioError",),
    ".solvers": ("available_solvers", "cross_check", "make_solver", "solve"),
    ".state": ("StepState",),
    ".stream": ("Stream", "StreamStep"),
    ".tasks": (
        "AbsoluteTask",
        "HandPose",
        "IndependentTask",
        "JointLimitAvoidance",
        "ObstacleAvoidance",
        "Posture",
        "Ramp",
        "RelativeTask",
    ),
    ".trajectory": ("PoseTrajectory", "offset_pose", "pose_from"),
}
_HOME = {name: module for module, names in _HOMES.items() for name in names}
"""The module each public name is imported from (``robots`` is a subpackage)."""


def __getattr__(name: str) -> Any:
    """A public name, imported from its module the first time it is asked for."""
    if name == "robots":
        return importlib.import_module(".robots", __name__)
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOME[name], __name__), name)
    globals()[name] = value  # the next look-up does not come here
    return value


def __dir__() -> list[str]:
    """The module's names, the not yet imported public ones included."""
    return sorted({*globals(), *__all__})
