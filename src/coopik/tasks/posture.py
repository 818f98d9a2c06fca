"""Posture regularisation: a weak pull of every joint towards a reference configuration."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .base import Array, TaskRows, prefixed

if TYPE_CHECKING:
    from ..state import StepState


@dataclass
class Posture:
    """Rows ``I qdot = gain (q_ref - q)``: keeps the redundancy from drifting (weighted).

    Attributes:
        reference: the configuration to pull towards (rad or m per joint).
        gain: 1/s.
        weight: the rows' weight in ``Q``; keep it small so it only regularises.
    """

    reference: ArrayLike
    gain: float = 1.0
    weight: float = 1e-2
    name: str = "posture"
    _reference: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._reference = np.array(self.reference, dtype=float)
        if self.weight < 0 or self.gain < 0:
            raise ValueError(f"Posture needs gain, weight >= 0, got {self.gain}, {self.weight}")

    def rows(self, state: StepState) -> TaskRows:
        """One unit row per joint."""
        system = state.system
        if self._reference.shape != (system.nq,):
            raise ValueError(
                f"Posture reference has shape {self._reference.shape}, the system has "
                f"{system.nq} joints"
            )
        target = self.gain * (self._reference - system.q)
        labels = prefixed(self.name, system.joint_names)
        return TaskRows(np.eye(system.nq), target, np.full(system.nq, self.weight), labels)
