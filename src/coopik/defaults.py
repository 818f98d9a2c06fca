"""Defaults and choices the command line shows in its help, in a module that imports nothing.

``coopik --help`` (and each subcommand's) is built before the library is imported, so the
values it prints live here; the modules that use them import them from here (and re-export them:
`coopik.runner.MAX_STEPS`, `coopik.bench.DEFAULT_SCENARIO`, ...).
"""

from __future__ import annotations

from pathlib import Path

MAX_STEPS = 200_000
"""The most control steps a case may take unless the caller allows more (``max_steps``,
``coopik run --max-steps``): a ``duration`` or ``dt`` off by orders of magnitude would
otherwise run until killed."""

DEFAULT_SCENARIO = Path("configs") / "scenarios" / "paper.yaml"
"""The scenario ``coopik bench`` benchmarks when none is given, relative to the current
directory."""
REFERENCE = "closed-form-pinv"
"""The solver ``coopik bench`` compares every other one with."""
STEP_REPEAT = 200
"""Default repeats of `coopik.timing.step_breakdown` (its numbers are medians over them)."""

BACKENDS = ("local", "ray")
"""Where ``coopik sweep`` runs: a local process pool or a Ray cluster."""
