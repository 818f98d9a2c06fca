"""Driving two arms on-line from their measured state (`coopik drive`).

The interface (`Arms`, `Measured`, `ArmFault`, `JointLimits`) imports nothing heavy; the loop
(`drive`, `LoopOptions`, `DriveLog`), the controller it builds once the arms are open
(`CaseController`, a `ControllerFactory`), the MuJoCo backend (`MujocoArms`) and the real-time
settings (`RealtimeSettings`) are imported the first time they are asked for.
"""

from __future__ import annotations

import importlib
from typing import Any

from .arms import ArmFault, Arms, JointLimits, Measured

_HOME = {
    "drive": ".loop",
    "LoopOptions": ".loop",
    "DriveLog": ".loop",
    "CaseController": ".planning",
    "ControllerFactory": ".planning",
    "MujocoArms": ".mujoco",
    "RealtimeSettings": ".realtime",
}
"""The module each lazily imported public name comes from."""

__all__ = ["ArmFault", "Arms", "DriveLog", "JointLimits", "LoopOptions", "Measured"]
__all__ += ["CaseController", "ControllerFactory", "MujocoArms", "RealtimeSettings", "drive"]


def __getattr__(name: str) -> Any:
    """A public name, imported from its module the first time it is asked for."""
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOME[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names, the not yet imported public ones included."""
    return sorted({*globals(), *__all__})
