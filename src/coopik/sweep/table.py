"""``runs.parquet``: the sweep's one table, committed in atomic batches.

Every commit writes the whole table (the previous row groups copied one at a time, then the
new batch) to a temporary file beside it and renames it over the old one: a reader, a crash
or a Ctrl-C sees the previous table or the new one, never half of one. Memory holds one row
group, not the table. The file's metadata records the sweep's fingerprint, so a resumed
sweep refuses a table of another one.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .execute import OK
from .plan import SweepError, SweepPlan

RUNS = "runs.parquet"
FINGERPRINT = b"coopik.sweep.fingerprint"
SPEC = b"coopik.sweep.spec"


class RunTable:
    """The runs table of a sweep in `directory` (created on the first commit)."""

    def __init__(self, directory: str | Path, plan: SweepPlan) -> None:
        self.path = Path(directory) / RUNS
        self.metadata = {
            FINGERPRINT: plan.fingerprint().encode(),
            SPEC: json.dumps(plan.spec.model_dump(mode="json")).encode(),
        }
        if self.path.exists():
            found = pq.read_schema(self.path).metadata or {}
            if found.get(FINGERPRINT) != self.metadata[FINGERPRINT]:
                raise SweepError(
                    f"{self.path} holds the runs of another sweep (its file or scenario "
                    "changed): give another --out, or delete it to start over"
                )

    def finished(self) -> tuple[set[int], set[int]]:
        """The indices of the runs in the table, and those of the failed ones."""
        if not self.path.exists():
            return set(), set()
        table = pq.read_table(self.path, columns=["index", "status"])
        columns = (table.column("index").to_pylist(), table.column("status").to_pylist())
        rows = dict(zip(*columns, strict=True))
        return set(rows), {i for i, status in rows.items() if status != OK}

    def commit(self, rows: list[dict[str, Any]]) -> None:
        """Append `rows` to the table, atomically."""
        if not rows:
            return
        batch = pa.Table.from_pylist(rows)
        old = pq.ParquetFile(self.path) if self.path.exists() else None
        schemas = [batch.schema] if old is None else [old.schema_arrow, batch.schema]
        schema = pa.unify_schemas(schemas, promote_options="permissive")
        schema = schema.with_metadata(self.metadata)
        fd, tmp = tempfile.mkstemp(prefix=f".{RUNS}.", dir=self.path.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would hide the table from others
        try:
            with pq.ParquetWriter(tmp, schema) as writer:
                for k in range(old.num_row_groups if old is not None else 0):
                    writer.write_table(_conform(old.read_row_group(k), schema))
                writer.write_table(_conform(batch, schema))
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise
        finally:
            if old is not None:
                old.close()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _conform(table: pa.Table, schema: pa.Schema) -> pa.Table:
    """`table` with `schema`'s columns, in its order (missing ones null) and types."""
    columns = [
        table.column(f.name) if f.name in table.column_names else pa.nulls(len(table), f.type)
        for f in schema
    ]
    return pa.Table.from_arrays(columns, names=schema.names).cast(schema)


def read_spec(directory: str | Path) -> dict[str, Any]:
    """The sweep spec (as JSON data) a runs table in `directory` was written by."""
    path = Path(directory) / RUNS
    if not path.exists():
        raise SweepError(f"{path}: no runs table (run coopik sweep with --out {directory})")
    return json.loads((pq.read_schema(path).metadata or {})[SPEC])
