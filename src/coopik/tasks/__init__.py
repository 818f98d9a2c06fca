"""Tasks: each writes its rows of the step problem for the current state."""

from .absolute import AbsoluteTask
from .avoidance import JointLimitAvoidance, ObstacleAvoidance
from .base import PrimaryTask, Ramp, SecondaryTask, TaskRows, Weight
from .pose import HandPose, IndependentTask, PoseTarget, RelativeTask, constant_target, pose_error
from .posture import Posture

__all__ = [
    "AbsoluteTask",
    "HandPose",
    "IndependentTask",
    "JointLimitAvoidance",
    "ObstacleAvoidance",
    "PoseTarget",
    "Posture",
    "PrimaryTask",
    "Ramp",
    "RelativeTask",
    "SecondaryTask",
    "TaskRows",
    "Weight",
    "constant_target",
    "pose_error",
]
