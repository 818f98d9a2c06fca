"""Shared fixtures: the shipped two-arm system and the single-URDF torso robot."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import coopik

DATA = Path(__file__).parent / "data"
TORSO_URDF = DATA / "torso_dual_arm.urdf"
REPO = Path(__file__).parent.parent
SCENARIOS = REPO / "configs" / "scenarios"


def load_benchmark(name: str) -> ModuleType:
    """The script ``benchmarks/<name>.py`` as a module (the folder is not a package)."""
    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def shipped_pair() -> coopik.DualArm:
    """The shipped Panda and iiwa 14 facing each other 1.2 m apart."""
    base2 = np.eye(4)
    base2[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base2[:3, 3] = [1.2, 0.0, 0.0]
    return coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("iiwa14", base=base2))


def torso_robot() -> coopik.DualArm:
    """The test robot: one URDF, a torso joint shared by both 4-joint arms."""
    return coopik.DualArm.from_urdf(TORSO_URDF, hands=("left_hand", "right_hand"))


@pytest.fixture(scope="session")
def pair() -> coopik.DualArm:
    return shipped_pair()


@pytest.fixture(scope="session")
def torso() -> coopik.DualArm:
    return torso_robot()


def random_q(system: coopik.DualArm, rng: np.random.Generator, shrink: float = 0.9) -> np.ndarray:
    """A random configuration inside the limits (shrunk towards mid-range); a continuous
    joint's angle anywhere in [-pi, pi] (times `shrink`)."""
    mid, half = system.neutral(), 0.5 * (system.upper - system.lower)
    half = np.where(np.isfinite(half), half, np.pi)
    return mid + shrink * half * rng.uniform(-1, 1, system.nq)
