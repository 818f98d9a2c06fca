"""``coopik sim``: play saved runs in MuJoCo (and the ``--sim`` flag of ``coopik run``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..sim import SIM_FILES, require_mujoco
from ._common import EXIT_SIM_FAILED, add_extra_flag, require_or_exit
from ._saved import add_saved_arguments, saved_cases

if TYPE_CHECKING:
    import numpy as np

    from ..scenario import Case


def add_sim_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--sim`` to a subcommand (``coopik run``)."""
    add_extra_flag(
        parser,
        "--sim",
        require_mujoco,
        "also play each case in MuJoCo: DIR/<case>/sim.json and sim_*.png "
        '(needs the sim extra: pip install -e ".[sim]")',
    )


def simulate(
    cases: Iterable[tuple[Case, np.ndarray, np.ndarray, Path]],
    checkpoint: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """Play each ``(case, t, q, case_dir)`` in MuJoCo and write its files; print a table.

    A case whose model does not compile or whose playback fails gets a ``sim.json`` holding
    only the one-line ``error`` (and a warning on stderr); the others go on. Its row holds the
    same ``error``. A case whose simulated arms do not follow the plan (`coopik.sim.verdict`)
    has its reasons in ``failed_because``, printed one a line under the table. `checkpoint`
    is called at every simulated step (``coopik run``'s interrupt check; what it raises is not
    caught)."""
    from ..sim.play import play, sim_for
    from ..sim.report import failed_summary, summary, write_sim, write_sim_error
    from ._progress import progress_bar

    rows = []
    for case, t, q, folder in cases:
        bar = progress_bar(f"sim {case.name}")

        def on_step(done: int, total: int, bar=bar) -> None:
            if checkpoint is not None:
                checkpoint()
            bar(done, total)

        try:
            sim = sim_for(case, float(t[1] - t[0]))
            run = play(case, t, q, sim, on_step=on_step)
        except (ValueError, RuntimeError, ArithmeticError) as exc:
            row = failed_summary(exc)
            write_sim_error(folder, row)
            print(f"warning: {case.name}: physics check failed: {row['error']}", file=sys.stderr)
            rows.append(row | {"case": case.name})
            continue
        finally:
            bar.close()
        write_sim(folder, run, sim)
        rows.append(summary(run, sim) | {"case": case.name})
    print(sim_table(rows))
    for row in rows:
        for reason in row.get("failed_because", ()):
            print(f"{row['case']}: the simulated arms do not follow the plan: {reason}")
    return rows


def sim_failed(row: dict[str, Any]) -> bool:
    """Whether the physics check failed on the case of `row` (a `simulate` row): its playback
    raised (``error``) or its simulated arms do not follow the plan (``follows_plan``)."""
    return "error" in row or not row["follows_plan"]


def sim_table(rows: list[dict[str, Any]]) -> str:
    """A short table of the ``sim.json`` numbers that tell cases apart."""
    head = (
        f"{'case':<18}{'arm contacts':>13}{'first (s)':>10}{'world':>7}{'at limit':>9}"
        f"{'track (rad)':>13}{'rel (m)':>10}{'rel (rad)':>11}"
        f"{'torque ratio':>14}{'saturated':>11}{'F int (N)':>11}{'T int (N m)':>13}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['case']:<18}physics check failed: {r['error']}")
            continue
        first = r["first_arm_contact_time"]
        force, torque = r.get("max_internal_force"), r.get("max_internal_torque")
        lines.append(
            f"{r['case']:<18}{r['arm_contact_steps']:>13}"
            f"{'-' if first is None else f'{first:.3f}':>10}{r['world_contact_steps']:>7}"
            f"{r['joint_limit_steps']:>9}"
            f"{r['max_tracking_error']:>13.2e}{r['max_relative_error_m']:>10.2e}"
            f"{r['max_relative_error_rad']:>11.2e}{r['max_torque_ratio']:>14.2f}"
            f"{r['saturated_steps']:>11}"
            f"{'-' if force is None else f'{force:.3f}':>11}"
            f"{'-' if torque is None else f'{torque:.3f}':>13}"
        )
    return "\n".join(lines)


def cmd_sim(args: argparse.Namespace) -> int:
    """``coopik sim``: play the cases saved in a ``coopik run`` folder in MuJoCo."""
    import numpy as np

    from ..outputs import record_written
    from ..results import TRAJECTORY_NPZ

    require_or_exit(require_mujoco)
    folder = Path(args.dir)
    saved = saved_cases(folder, TRAJECTORY_NPZ, args.case, args.scenario)
    work = []
    for path, case in saved:
        with np.load(path / TRAJECTORY_NPZ) as npz:
            t, q = npz["t"], npz["q"]
        work.append((case, t, q, path))
    rows = simulate(work)
    record_written(
        folder, (path / name for path, _ in saved for name in SIM_FILES if (path / name).exists())
    )
    return EXIT_SIM_FAILED if any(sim_failed(r) for r in rows) else 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik sim`` to the subcommands."""
    sim = sub.add_parser(
        "sim",
        help="play runs saved by coopik run in MuJoCo (contacts, tracking, torques, object)",
        description="Play every case saved in DIR in MuJoCo and write DIR/<case>/sim.json, "
        "sim.npz, sim_tracking_error.png, sim_contacts.png and, with a held object, "
        'sim_internal_force.png. Needs the sim extra: pip install -e ".[sim]". '
        f"Exit status: 0; 2 bad input; {EXIT_SIM_FAILED} the physics check failed on a case: "
        "its playback failed (sim.json holds the error) or its simulated arms do not follow "
        "the plan (primary-task error over the run's tolerance, or actuators saturated for "
        "longer than 20 ms per s of trajectory; sim.json's failed_because says why).",
        epilog="example: coopik sim out/paper",
    )
    add_saved_arguments(sim)
    sim.set_defaults(func=cmd_sim)
