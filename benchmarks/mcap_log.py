"""What ``--mcap`` adds to a run: the time to write each case's ``run.mcap``.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/mcap_log.py [--repeats 5]

Runs every case of ``paper.yaml`` (4 cases, 1100 steps each) once, then writes each case's MCAP
log to memory `--repeats` times (`coopik.export.mcap_log.write_log`) and prints, per case, the
median write time beside the run's own time, the file size, and the library encoder's time for
one state's capsule markers (``mcap_ros2``'s writer, which coopik's CDR layouts replace).
"""

from __future__ import annotations

import argparse
import io
import platform
import statistics
import time
from pathlib import Path

from mcap_ros2.writer import Writer

import coopik
from coopik.export.mcap_log import MARKER_ARRAY, write_log
from coopik.export.ros2_msgs import datatype, schema_text

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"


def library_marker_seconds(log: bytes, repeats: int) -> float:
    """Median time of mcap_ros2's writer encoding the first ``/capsules`` message again."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    reader = make_reader(io.BytesIO(log), decoder_factories=[DecoderFactory()])
    decoded = next(d for _, c, _, d in reader.iter_decoded_messages() if c.topic == "/capsules")
    writer = Writer(io.BytesIO())
    schema = writer.register_msgdef(datatype(MARKER_ARRAY), schema_text(MARKER_ARRAY))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        writer.write_message("/capsules", schema, decoded, log_time=0)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="writes per case (default: 5)")
    args = parser.parse_args()
    print(f"coopik {coopik.__version__}, Python {platform.python_version()}")
    scenario = coopik.load_scenario(SCENARIOS / "paper.yaml")
    total = 0.0
    print(f"{'case':<18}{'steps':>7}{'run (s)':>9}{'write (s)':>11}{'size (kB)':>11}")
    for name, case in scenario.cases.items():
        start = time.perf_counter()
        record = coopik.run_case(case).record
        ran = time.perf_counter() - start
        times = []
        for _ in range(args.repeats):
            buffer = io.BytesIO()
            start = time.perf_counter()
            write_log(buffer, case, record.t, record.q, record.qdot)
            times.append(time.perf_counter() - start)
        written = statistics.median(times)
        total += written
        size = len(buffer.getvalue()) / 1e3
        print(f"{name:<18}{record.steps:>7}{ran:>9.2f}{written:>11.3f}{size:>11.0f}")
    print(f"all cases: {total:.2f} s of writing (medians)")
    marker = library_marker_seconds(buffer.getvalue(), args.repeats)
    print(f"mcap_ros2's encoder, one state's capsule markers: {marker * 1e3:.1f} ms (median)")


if __name__ == "__main__":
    main()
