"""Real-time settings for the loop, as robot control loops use them (Linux).

`realtime` asks for each one and keeps what it got: ``SCHED_FIFO`` at a priority (the loop
runs before every ordinary process), the loop pinned to one core (its caches stay its own),
all memory locked (``mlockall``: no page fault mid-step), and the CPUs kept out of their idle
states (``/dev/cpu_dma_latency`` held at 0, the kernel's PM QoS request, as ``cyclictest``
does: an idle CPU polls instead of halting, so a sleeping loop wakes in microseconds; on the
2-core VM of ``benchmarks/drive.py`` it took the median lateness of a 0.8 ms sleep from 41-45 to
16-17 us; every CPU of the machine polls while the loop runs). Whatever the process may not do
(``SCHED_FIFO`` and ``mlockall`` need ``CAP_SYS_NICE`` / ``CAP_IPC_LOCK`` or an rtprio / memlock
limit, the latency request write access to ``/dev/cpu_dma_latency``) is named in
`Granted.refused`, and the loop runs without it. The garbage collector is
off for the loop in any case (`coopik.pauses`, through `coopik.Stream`).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field

MCL_CURRENT, MCL_FUTURE = 1, 2
CPU_LATENCY = "/dev/cpu_dma_latency"
"""The kernel's CPU latency request (PM QoS): held open with 0 written, no CPU idles deeper than
polling; closing it withdraws the request."""


@dataclass(frozen=True)
class RealtimeSettings:
    """What to ask for: the ``SCHED_FIFO`` `priority` (1-99), the `cpu` to pin to (None: the
    last one the process may use), whether to lock memory and whether to keep the CPUs out of
    their idle states (`CPU_LATENCY`)."""

    priority: int = 10
    cpu: int | None = None
    lock_memory: bool = True
    cpu_awake: bool = True


@dataclass
class Granted:
    """What `realtime` got (`granted`) and what it was refused, with the reason (`refused`)."""

    granted: list[str] = field(default_factory=list)
    refused: list[str] = field(default_factory=list)

    def warning(self) -> str | None:
        """One line naming what was not granted (None when everything was)."""
        if not self.refused:
            return None
        return "realtime: not granted: " + "; ".join(self.refused) + " (running without)"


@contextlib.contextmanager
def realtime(settings: RealtimeSettings | None) -> Iterator[Granted]:
    """The block with `settings` (None: nothing asked), each undone after it."""
    got = Granted()
    if settings is None:
        yield got
        return
    with contextlib.ExitStack() as undo:
        _fifo(settings.priority, got, undo)
        _pin(settings.cpu, got, undo)
        if settings.lock_memory:
            _lock(got, undo)
        if settings.cpu_awake:
            _awake(got, undo)
        yield got


def _fifo(priority: int, got: Granted, undo: contextlib.ExitStack) -> None:
    what = f"SCHED_FIFO priority {priority}"
    try:
        before = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        got.refused.append(f"{what} ({_why(exc)})")
        return
    got.granted.append(what)
    undo.callback(os.sched_setscheduler, 0, before[0], before[1])


def _pin(cpu: int | None, got: Granted, undo: contextlib.ExitStack) -> None:
    try:
        before = os.sched_getaffinity(0)
        core = max(before) if cpu is None else cpu
        os.sched_setaffinity(0, {core})
    except (OSError, AttributeError, ValueError) as exc:
        got.refused.append(f"pinning to cpu {cpu} ({_why(exc)})")
        return
    got.granted.append(f"pinned to cpu {core}")
    undo.callback(os.sched_setaffinity, 0, before)


def _lock(got: Granted, undo: contextlib.ExitStack) -> None:
    name = ctypes.util.find_library("c")
    libc = ctypes.CDLL(name, use_errno=True) if name else None
    if libc is None or libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        errno = ctypes.get_errno() if libc is not None else 0
        reason = os.strerror(errno) if errno else "no libc"
        got.refused.append(f"mlockall ({reason})")
        return
    got.granted.append("memory locked")
    undo.callback(libc.munlockall)


def _awake(got: Granted, undo: contextlib.ExitStack) -> None:
    fd = None
    try:
        fd = os.open(CPU_LATENCY, os.O_WRONLY)
        os.write(fd, struct.pack("i", 0))
    except OSError as exc:
        if fd is not None:
            os.close(fd)
        got.refused.append(f"CPU latency 0 ({CPU_LATENCY}: {_why(exc)})")
        return
    got.granted.append("CPUs kept out of idle states")
    undo.callback(os.close, fd)


def _why(exc: BaseException) -> str:
    """The short reason of an OSError (its strerror), else the exception's text."""
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
