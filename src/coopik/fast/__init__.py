"""A compiled (numba) twin of the control step: `Controller.step`'s answer, several times faster.

`FastStep` compiles one controller; `Controller.run` uses it by default, whenever it compiles
the controller's parts (`SUPPORTED`; ``fast=True``, YAML ``solver: {fast: true}``, insists;
``fast=False`` takes the reference step). numba is a required dependency.
The first call compiles the kernels (once: numba caches them on disk). The numpy step stays the
reference: the tests check the two agree to 1e-9 rad/s along whole runs.
"""

from .step import SUPPORTED, FastStep, UnsupportedStepError

__all__ = ["SUPPORTED", "FastStep", "UnsupportedStepError"]
