"""What one control step reads: the time, the updated system, the pair readings and the
previous command (`StepState`).

It sits below everything that reads it (tasks, constraints, `coopik.assemble`, the controller)
and imports none of them, so the step's data flows one way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import DualArm
from .proximity import PairReadings, Proximity


@dataclass(frozen=True, eq=False)
class StepState:
    """What tasks read at one step: the time, the updated system and the pair readings.

    Attributes:
        t: time (s).
        system: the `DualArm`, already updated at this step's ``q``.
        pairs: the watched pairs' distances, or None when no `Proximity` is watched.
        qdot_prev: the previous step's command (rad/s; zeros at the start of a run, from
            rest), which acceleration limits bound the change from; None: at rest.
    """

    t: float
    system: DualArm
    pairs: PairReadings | None = None
    qdot_prev: np.ndarray | None = None

    @classmethod
    def at(
        cls,
        system: DualArm,
        q: np.ndarray,
        t: float = 0.0,
        proximity: Proximity | None = None,
        qdot_prev: np.ndarray | None = None,
    ) -> StepState:
        """Update `system` at `q` and read `proximity`: the one kinematics pass of a step."""
        system.update(q)
        return cls(t, system, proximity.read() if proximity is not None else None, qdot_prev)
