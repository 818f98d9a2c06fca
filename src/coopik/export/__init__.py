"""Runs written for the tools robotics people read them with: MCAP logs with ROS 2 message
types (`coopik.export.mcap_log`, the ``mcap`` extra: ``pip install -e ".[mcap]"``).

Importing this package needs no extra; `require_mcap` says what to install before
`coopik.export.mcap_log` is imported.
"""

from __future__ import annotations

MCAP_FILE = "run.mcap"
"""The file name of a case's MCAP log, in its case folder."""

INSTALL_HINT = 'pip install -e ".[mcap]"  (or: pip install mcap mcap-ros2-support)'
"""What to run when the MCAP libraries are missing."""


def require_mcap() -> None:
    """Raise ImportError with the install command when `mcap` cannot be imported."""
    try:
        import mcap  # noqa: F401
    except ImportError as exc:
        raise ImportError(f"MCAP logs need the mcap library: {INSTALL_HINT}") from exc
