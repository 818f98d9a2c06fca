"""Driving two arms on-line from their measured state (`coopik drive`)."""

from .arms import ArmFault, Arms, Measured

__all__ = ["ArmFault", "Arms", "Measured"]
