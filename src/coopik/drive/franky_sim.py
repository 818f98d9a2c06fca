"""franky-sim as a context manager: two simulated FR3 arms that speak the libfranka protocol.

`FrankySim` starts franky-sim's MuJoCo server headless in a subprocess of its own (its GIL and
its 1 ms tick apart from the control loop's process; and a process a test can kill), under
``SCHED_FIFO`` when the process may use it, and waits until it serves both arms. The arms then
answer at `FrankySim.hosts` (127.0.0.1 and 127.0.0.2) exactly as real arms do, so
``FrankyArms(sim.hosts)`` drives them.

franky-sim's clock is its own: it advances one millisecond per simulation step, and on a
loaded machine the steps run slower than the wall (see ``docs/franka.md`` for measured real-time
factors). `add_robot` takes a base translation only (no rotation); the FR3 model is franky-sim's
``fr3.xml`` (the URDF coopik reads is its ``fr3.urdf``: ``installed:franky_sim/assets/fr3.urdf``).

Run as a module, this file is the server: ``python -m coopik.drive.franky_sim '<json>'``.
"""

from __future__ import annotations

import collections
import json
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

import numpy as np

from .franky import INSTALL_HINT, require_franky

if TYPE_CHECKING:
    from ..scenario import Case

__all__ = ["FrankySim", "FrankySimError", "placement"]

STARTUP_TIMEOUT_S = 60.0
"""Wall seconds the server may take to import MuJoCo, build the scene and bind its sockets."""


class FrankySimError(RuntimeError):
    """franky-sim could not be started (the message holds what the server printed)."""


class FrankySim:
    """franky-sim serving two FR3 arms, one at each base translation of `positions` (m).

    Args:
        positions: each arm's base translation in the world (x, y, z), arm 1 first.
        initial_q: each arm's start configuration (7 joints, rad); None: franky-sim's default
            (0, 0, 0, -1.57, 0, 1.57, 0.785).
        realtime_priority: the ``SCHED_FIFO`` priority of the server process (what ``chrt -f``
            sets); used when the process may (`FrankySim.realtime` says whether it did), None:
            plain scheduling. The default, 5, is below ``coopik drive --realtime``'s 10, so
            the loop preempts the server: a server slower than real time never sleeps.
        startup_timeout_s: wall seconds to wait for the server to serve both arms.

    Use it as a context manager; the server stops (cleanly, then by force) on exit.
    `FrankySim(*placement(case))` places a scenario case's two arms.
    """

    def __init__(
        self,
        positions: Sequence[Sequence[float]],
        *,
        initial_q: Sequence[Sequence[float]] | None = None,
        realtime_priority: int | None = 5,
        startup_timeout_s: float = STARTUP_TIMEOUT_S,
    ) -> None:
        self.positions = [_vector(p, 3, f"positions[{i}]") for i, p in enumerate(positions)]
        if len(self.positions) != 2:
            raise ValueError(f"FrankySim needs two base positions, got {len(self.positions)}")
        self.initial_q = (
            None
            if initial_q is None
            else [_vector(q, 7, f"initial_q[{i}]") for i, q in enumerate(initial_q)]
        )
        if self.initial_q is not None and len(self.initial_q) != 2:
            raise ValueError(f"FrankySim needs two start configurations, got {len(self.initial_q)}")
        self.realtime_priority = realtime_priority
        self.startup_timeout_s = startup_timeout_s
        self.hosts: tuple[str, ...] = ()
        """The arms' addresses, arm 1 first (set once the server serves them)."""
        self.realtime = False
        """Whether the server runs under ``SCHED_FIFO``."""
        self._process: subprocess.Popen[str] | None = None
        self._output: collections.deque[str] = collections.deque(maxlen=200)

    def __enter__(self) -> FrankySim:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return self._process is not None and self._process.poll() is None

    def start(self) -> None:
        """Start the server and wait until it serves both arms.

        Raises:
            ImportError: franky-sim is not installed (the message names the extra).
            FrankySimError: the server exited or did not report ready in time.
        """
        require_franky_sim()
        config = {
            "positions": self.positions,
            "initial_q": self.initial_q,
            "priority": self.realtime_priority,
            "parent": os.getpid(),
        }
        self._process = subprocess.Popen(
            [sys.executable, "-m", "coopik.drive.franky_sim", json.dumps(config)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env={**os.environ, "PYTHONPATH": _pythonpath()},
            cwd=_SOURCE_ROOT,  # `-m` puts the cwd first on sys.path: nothing there to shadow
        )
        ready = _read_output(self._process, self._output, self.startup_timeout_s)
        if ready is None:
            self.stop(timeout_s=1.0)
            printed = "".join(self._output).strip() or "no output"
            raise FrankySimError(f"franky-sim did not start: {printed}")
        self.hosts = tuple(ready["hosts"])
        self.realtime = bool(ready["realtime"])

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop the server cleanly (SIGTERM: it closes its sockets), by force after
        `timeout_s`. Safe to call twice."""
        process, self._process = self._process, None
        if process is None:
            return
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        if process.stdout is not None:
            process.stdout.close()

    def kill(self) -> None:
        """Stop the server abruptly (SIGKILL), as a crashed or unplugged controller: the arms
        stop answering mid-motion."""
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
            self._process.wait()

    @property
    def output(self) -> str:
        """The last lines the server printed (its warnings), for diagnostics."""
        return "".join(self._output)


def require_franky_sim() -> None:
    """ImportError with the install command when franky-sim (or franky) is not installed; the
    server is looked up, not imported (it pulls in MuJoCo's viewer)."""
    import importlib.util

    require_franky()
    if importlib.util.find_spec("franky_sim") is None:
        raise ImportError(f"franky-sim is not installed: {INSTALL_HINT}")


def placement(case: Case) -> tuple[list[list[float]], list[list[float]]]:
    """A scenario case's two arms as franky-sim places them: each base's translation (m) and
    start configuration (rad), arm 1 first.

    Raises:
        ValueError: naming the item, when the case is one URDF for both arms (``system``), an
            arm has not seven joints, or a base is rotated (franky-sim's ``add_robot`` takes a
            translation only).
    """
    spec = case.spec
    if spec.robots is None:
        raise ValueError(
            f"{case.source}: franky-sim serves two FR3 arms: give robots:, not system:"
        )
    positions, starts = [], []
    for i, robot in enumerate(spec.robots):
        if len(robot.q0) != 7:
            raise ValueError(
                f"{case.source}: robots.{i}: franky-sim serves FR3 arms (7 joints), this one "
                f"has {len(robot.q0)}"
            )
        base = robot.base
        turns = [np.zeros(3) if v is None else np.asarray(v) for v in (base.rpy, base.axis_angle)]
        unturned = base.quaternion is None or np.allclose(np.abs(base.quaternion[3]), 1.0)
        if not (unturned and all(np.allclose(v, 0.0) for v in turns)):
            raise ValueError(
                f"{case.source}: robots.{i}.base: franky-sim places an arm by a translation "
                "only; this base is rotated"
            )
        positions.append(list(base.position))
        starts.append(list(robot.q0))
    return positions, starts


def _vector(values: Sequence[float], n: int, what: str) -> list[float]:
    out = np.asarray(values, dtype=float)
    if out.shape != (n,) or not np.all(np.isfinite(out)):
        raise ValueError(f"{what} must be {n} finite numbers, got {values!r}")
    return [float(v) for v in out]


_SOURCE_ROOT = str(Path(__file__).resolve().parents[2])
"""The folder this coopik is imported from (holding the ``coopik`` package)."""


def _pythonpath() -> str:
    """`_SOURCE_ROOT`, then the caller's ``PYTHONPATH``: the server runs this same coopik (a
    worktree's, not the installed one)."""
    return os.pathsep.join(p for p in (_SOURCE_ROOT, os.environ.get("PYTHONPATH", "")) if p)


def _read_output(
    process: subprocess.Popen[str], output: collections.deque[str], timeout_s: float
) -> dict | None:
    """The server's ready line (JSON), or None if the process exits or stays silent for
    `timeout_s`. A daemon thread keeps reading the server's output into `output` (so the pipe
    never fills and blocks the server)."""
    found: list[dict] = []
    ready = threading.Event()

    def read() -> None:
        assert process.stdout is not None
        try:
            for line in process.stdout:
                if not found and line.startswith("{"):
                    found.append(json.loads(line))
                    ready.set()
                else:
                    output.append(line)
        except ValueError:  # the pipe closed by `stop`
            pass
        ready.set()

    threading.Thread(target=read, daemon=True).start()
    ready.wait(timeout_s)
    return found[0] if found else None


# ------------------------------------------------------------------------------------ the server


def _serve(config: dict) -> None:
    """Build franky-sim's two-arm scene, bind both arms, report ready, tick until SIGTERM
    (or until the process that started it is gone)."""
    realtime = False
    if config.get("priority") is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(config["priority"])))
            realtime = True
        except (AttributeError, OSError, PermissionError):
            realtime = False
    import franky_sim
    from franky_sim.mujoco_simulator import MujocoSimulator

    sim = MujocoSimulator(enable_visualization=False)
    sim.init()
    starts = config.get("initial_q") or [None, None]
    for position, q0 in zip(config["positions"], starts, strict=True):
        extra = {} if q0 is None else {"initial_q": tuple(q0)}
        sim.add_robot(position=tuple(position), **extra)
    server = franky_sim.SimulationServer(sim)
    server.init()
    stopping = threading.Event()

    def on_term(signum: int, frame: FrameType | None) -> None:
        stopping.set()

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    server.run_once()
    hosts = [robot.hostname for robot in sim.robots]
    print(json.dumps({"hosts": hosts, "realtime": realtime}), flush=True)
    ticks = 0
    try:
        while not stopping.is_set():
            server.run_once()
            ticks += 1
            if ticks % 500 == 0 and os.getppid() != config["parent"]:
                break  # the caller died without stopping the server: no orphan keeps serving
    finally:
        server.cleanup()
        sim.cleanup()


if __name__ == "__main__":
    _serve(json.loads(sys.argv[1]))
