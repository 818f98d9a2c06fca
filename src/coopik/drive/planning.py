"""The controller a drive plans with, built once the arms are open (`ControllerFactory`), so its
hard constraints can be those of the arms as they are driven: the lower of the system's joint
limits and the ones the arms apply themselves (`coopik.drive.Arms.limits`: franky's), joint by
joint. `CaseController` is the factory of a scenario's case, the one ``coopik drive`` uses."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from .arms import JointLimits, lowered

if TYPE_CHECKING:
    from ..controller import Controller
    from ..scenario import Case


class ControllerFactory(Protocol):
    """Builds the controller `coopik.drive.loop.drive` runs, once the arms are open."""

    dt: float
    """The period of the controllers it builds (s): the log's before one is built (arms that
    never open)."""

    def __call__(self, own: JointLimits | None) -> Controller:
        """The controller for arms whose own joint limits are `own` (None: they apply none)."""
        ...


@dataclass(frozen=True)
class CaseController:
    """`ControllerFactory` of `case`: ``case.controller(solver, fast)``, its hard constraints
    (``constraints.joint_velocities``, ``joint_accelerations`` and the braking of
    ``joint_positions``, those the file enables) at the lower of the system's and the arms' own
    velocity and acceleration limits, joint by joint (`coopik.drive.arms.lowered`; the joint
    position limits are the system's). A plan then never asks for a command the arms would
    refuse or reshape. The case's system keeps its own limits: the run's metrics judge by them
    (``metrics.json``), ``drive.json`` by the lower ones."""

    case: Case
    solver: str | None = None
    """Overrides the file's solver (as `coopik.scenario.Case.controller`)."""
    fast: bool | None = None
    """Overrides ``solver.fast`` (as `coopik.scenario.Case.controller`)."""

    @property
    def dt(self) -> float:
        """The case's period (s)."""
        return self.case.spec.dt

    def __call__(self, own: JointLimits | None) -> Controller:
        """The case's controller planning within `own` too (None: within the system's)."""
        if own is None:
            return self.case.controller(self.solver, self.fast)
        system = self.case.system
        limits = lowered(system.velocity_limit, system.acceleration_limit, own)
        return self.case.controller(
            self.solver,
            self.fast,
            velocity_limit=limits.velocity,
            acceleration_limit=limits.acceleration,
        )
