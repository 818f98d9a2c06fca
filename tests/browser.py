"""Headless Chromium for the tests that look at a page (the replay, the docs site).

Pages are opened offline: every host name fails to resolve, so a page that needs the network
shows it. Tests that use `chromium` take the `needs_chromium` mark (skipped, with its reason,
where Debian's ``chromium`` is not installed; .ci/run installs it).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="needs `chromium` on PATH (apt-get install chromium)"
)
# Headless Chromium has no GPU: WebGL runs on SwiftShader through ANGLE, which Chromium only
# gives to pages that opt in (--enable-unsafe-swiftshader; the silent fallback is deprecated).
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--force-device-scale-factor=1",
]


def chromium(
    url: str, profile: Path, *args: str, window: tuple[int, int] = (1000, 700)
) -> subprocess.CompletedProcess:
    """Open `url` in a fresh headless Chromium (profile folder `profile`) with extra `args`
    (``--dump-dom``, ``--screenshot=FILE``...) in a `window` of (width, height) pixels."""
    assert CHROMIUM is not None
    size = f"--window-size={window[0]},{window[1]}"
    return subprocess.run(
        [CHROMIUM, *FLAGS, size, f"--user-data-dir={profile}", *args, url],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
