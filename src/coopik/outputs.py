"""The ``--out`` folder of ``coopik run``: checked before the work, written all at once, and
never a file coopik did not write deleted or overwritten.

A run writes everything into a hidden staging folder inside ``--out``, then publishes: each
file is renamed into place, the files the previous run listed but this one did not write are
removed (so the figures always describe exactly the case folders beside them), and the manifest
`MANIFEST` lists what is there now. A file coopik did not write is kept, and a folder that holds
files but no manifest is refused unless ``force`` (coopik then still only replaces the files
it is about to write). An interrupted run removes its staging folder, leaves the previous
results as they were and records the interruption in the manifest.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import tempfile
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .results import dumps_json, follow_umask

MANIFEST = "coopik-manifest.json"
"""The manifest's file name, in the ``--out`` folder."""
STAGING_PREFIX = ".coopik-staging."
"""The prefix of a run's staging folder inside ``--out``."""


class OutputError(ValueError):
    """An ``--out`` folder coopik cannot or must not write into (the message says why)."""


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _read_manifest(root: Path) -> dict[str, Any] | None:
    """The manifest in `root`, None when there is none; an OutputError when it is unreadable."""
    path = root / MANIFEST
    if not path.exists():
        return None
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
        files = document["files"]
        if not (isinstance(files, list) and all(isinstance(f, str) for f in files)):
            raise TypeError("files is not a list of names")
        outside = [f for f in files if f.startswith("/") or ".." in Path(f).parts or not f]
        if outside:
            raise ValueError(f"it lists {outside[0]!r}, which is outside {root}")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise OutputError(f"{path}: not a readable coopik manifest ({exc}); remove it") from exc
    return document


@dataclass
class OutputFolder:
    """The ``--out`` folder of one run.

    Attributes:
        root: the folder.
        force: write into a non-empty folder without a manifest, and replace files there
            that this run writes (other files are still kept).
    """

    root: Path
    force: bool = False
    previous: dict[str, Any] | None = field(default=None, init=False)
    staging: Path | None = field(default=None, init=False)

    def check(self, planned: Iterable[str]) -> None:
        """Refuse, before any work, a folder the run could not or must not write: a file,
        an unwritable place, or one holding files that coopik did not write, unless `force`.

        `planned` are the files (relative to `root`) the run will write.
        """
        root = self.root
        if root.exists() and not root.is_dir():
            raise OutputError(f"--out {root}: is a file, not a folder")
        existing = next(p for p in (root, *root.parents) if p.exists())
        if not existing.is_dir():
            raise OutputError(f"--out {root}: {existing} is a file, not a folder")
        if not os.access(existing, os.W_OK | os.X_OK):
            raise OutputError(f"--out {root}: {existing} is not writable")
        if not root.exists():
            return
        self.previous = _read_manifest(root)
        if self.force:
            return
        ours = set(self.previous["files"]) if self.previous else set()
        if self.previous is None and any(
            not p.name.startswith(STAGING_PREFIX) for p in root.iterdir()
        ):
            raise OutputError(
                f"--out {root}: not empty and not written by coopik (no {MANIFEST}): choose "
                "another folder, or pass --force to write into it (files coopik does not write "
                "are kept)"
            )
        clashes = sorted(f for f in planned if f not in ours and (root / f).exists())
        if clashes:
            raise OutputError(
                f"--out {root}: would overwrite {clashes[0]!r}"
                + (f" (and {len(clashes) - 1} more)" if len(clashes) > 1 else "")
                + ", which coopik did not write: move it, or pass --force"
            )

    def begin(self) -> Path:
        """Create `root` (if needed) and a fresh staging folder in it, before any work: an
        OutputError (and nothing left behind) when that fails; returns the staging folder."""
        missing = [p for p in (self.root, *self.root.parents) if not p.exists()]
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            self.staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.root))
        except OSError as exc:
            for folder in missing:  # deepest first
                try:
                    folder.rmdir()
                except OSError:
                    break
            raise OutputError(f"--out {self.root}: cannot write there ({exc.strerror})") from exc
        return self.staging

    def publish(self, summary: dict[str, Any]) -> list[str]:
        """Move every staged file into place, remove the previous run's files this run did not
        write, and write the manifest (with `summary`); returns the files written.

        SIGINT and SIGTERM wait until this is done: the folder is never left half-published.
        """
        assert self.staging is not None, "begin() first"
        blocked = {signal.SIGINT, signal.SIGTERM}
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
        try:
            written = sorted(
                str(p.relative_to(self.staging)) for p in self.staging.rglob("*") if p.is_file()
            )
            for relative in written:  # every check before the first move
                if (self.root / relative).is_dir():
                    raise OutputError(f"--out {self.root}: {relative} is a folder, not a file")
            for relative in written:
                source, target = self.staging / relative, self.root / relative
                follow_umask(source)
                _make_dirs(self.root, target.parent)
                os.replace(source, target)
            for relative in self._stale(written):
                path = self.root / relative
                if path.is_file():
                    path.unlink()
                _remove_empty_parents(self.root, path.parent)
            self.previous = _write_manifest(self.root, {"status": "complete", **summary}, written)
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
        return written

    def abort(self, reason: str) -> None:
        """Remove the staging folder and record in the manifest that a run was interrupted
        (`reason`); the previous results, and the files they list, stay as they were."""
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        if not self.root.is_dir():
            return
        previous = dict(self.previous or {"status": "none"})
        previous["interrupted"] = {"at": _now(), "reason": reason}
        _write_manifest(self.root, previous, list(previous.get("files", [])))

    def _stale(self, written: list[str]) -> list[str]:
        """The files the previous manifest lists that this run did not write."""
        if self.previous is None:
            return []
        now = set(written)
        return [f for f in self.previous["files"] if f not in now]


def _write_manifest(root: Path, document: dict[str, Any], files: list[str]) -> dict[str, Any]:
    """Write `root`'s `MANIFEST` atomically (a temporary file renamed into place): `document`
    with the time and the sorted `files`; returns what it wrote."""
    body = {**document, "written": _now(), "files": sorted(files)}
    tmp = root / f".{MANIFEST}.{os.getpid()}.tmp"
    try:
        tmp.write_text(dumps_json(body), encoding="utf-8")
        os.replace(tmp, root / MANIFEST)
    finally:
        tmp.unlink(missing_ok=True)
    return body


def record_written(root: Path, paths: Iterable[Path]) -> None:
    """Add `paths` (files coopik wrote later in `root`, e.g. ``coopik replay``'s pages) to
    the manifest of `root`, when it has one, so that a later run may replace them."""
    previous = _read_manifest(root)
    if previous is None:
        return
    added = {str(Path(p).resolve().relative_to(root.resolve())) for p in paths}
    _write_manifest(root, previous, sorted(set(previous["files"]) | added))


def _make_dirs(root: Path, folder: Path) -> None:
    """``mkdir -p`` of `folder` under `root`, refusing a file where a folder must be."""
    path = root
    for part in folder.relative_to(root).parts:
        path = path / part
        if path.exists() and not path.is_dir():
            raise OutputError(f"--out {root}: {path.relative_to(root)} is a file, not a folder")
        path.mkdir(exist_ok=True)


def _remove_empty_parents(root: Path, folder: Path) -> None:
    """Remove `folder` and its parents up to (not including) `root` while they are empty."""
    while folder != root and root in folder.parents:
        try:
            folder.rmdir()
        except OSError:  # not empty (a file the user keeps there), or gone
            return
        folder = folder.parent
