"""``coopik inspect``: what coopik sees of a URDF, and a picture of its fitted capsules."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import EXIT_BAD_INPUT


def cmd_inspect(args: argparse.Namespace) -> int:
    """Print the chains, joints, hand candidates and shapes; write the picture (and page)
    only when asked."""
    from ..model import DualArm
    from ..robot_report import draw_shapes, robot_report, write_neutral_replay
    from ..selfcollision import self_collision_pairs

    if args.html and not args.hands:
        print("error: --html needs --hands A B (the replay's two hands)", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        report = robot_report(args.urdf, args.package_dir)
        if args.hands:
            system = DualArm.from_urdf(args.urdf, tuple(args.hands), args.package_dir)
    except (ValueError, FileNotFoundError, ModuleNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(report.text(all_frames=args.all_frames))
    if args.hands:
        print(f"\nhands {args.hands[0]} and {args.hands[1]}: {system.nq} joints move them")
        for k, hand in enumerate(args.hands, start=1):
            own = [n for n, a in zip(system.joint_names, system.joint_arm, strict=True) if a == k]
            print(f"  hand {k} ({hand}) alone: {', '.join(own) or 'none'}")
        shared = [n for n, a in zip(system.joint_names, system.joint_arm, strict=True) if a == 0]
        print(f"  shared by both: {', '.join(shared) or 'none'}")
        try:
            pairs = self_collision_pairs(system, srdf=args.srdf, urdfs=[report.urdf])
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        table = pairs.table().splitlines()
        counts = len(pairs.counts()) + 1
        print("\n" + "\n".join(table if args.pairs else table[:counts]))
    if args.picture and args.picture != "none":  # "none": the old way to say no picture
        print(f"\npicture: {draw_shapes(report, Path(args.picture))}")
    if args.html:
        page = write_neutral_replay(args.urdf, tuple(args.hands), args.package_dir, args.html)
        print(f"replay of the neutral pose: {page}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik inspect`` to the subcommands."""
    inspect = sub.add_parser(
        "inspect",
        help="show what coopik sees of a URDF: joints, chains, hands, collision shapes",
        description="Read a URDF as coopik does and list its moving joints (kind, limits; "
        "continuous joints have none), the chains from the root to each leaf link, candidate "
        "hand frames and every <collision> element with the capsule(s) standing for it and "
        "their fit slack; with --picture, a picture of the capsules over the meshes at the "
        "neutral pose. Nothing is written unless asked (--picture, --html).",
        epilog="example: coopik inspect example-robot-data:ur_description/urdf/ur5_robot.urdf",
    )
    inspect.add_argument(
        "urdf",
        help="URDF path, shipped robot name, example-robot-data:<path under robots/> or "
        "installed:<python package>/<path> (e.g. installed:franky_sim/assets/fr3.urdf)",
    )
    inspect.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="D",
        help="folder holding the URDF's package:// meshes (repeatable; ROS_PACKAGE_PATH too)",
    )
    inspect.add_argument(
        "--hands", nargs=2, metavar=("A", "B"), help="two hand frames: say which joints move them"
    )
    inspect.add_argument(
        "--srdf",
        action="append",
        metavar="SRDF",
        help="with --hands: SRDF whose <disable_collisions> pairs are not watched as self "
        "pairs (repeatable; default: the SRDF beside the URDF, else the automatic matrix)",
    )
    inspect.add_argument(
        "--pairs",
        action="store_true",
        help="with --hands: list every self-collision candidate pair, + watched, - not (why)",
    )
    inspect.add_argument(
        "--picture",
        metavar="PNG",
        help="write a picture of the fitted capsules over the meshes (neutral pose) to PNG "
        "(default: no picture)",
    )
    inspect.add_argument(
        "--all-frames",
        action="store_true",
        help="list every frame after the ranked hand candidates (by default only the "
        "likeliest hands: tool, tcp, ee, flange, hand or gripper frames and chain ends)",
    )
    inspect.add_argument(
        "--html",
        metavar="HTML",
        help="also write the replay page of the neutral pose (needs --hands)",
    )
    inspect.set_defaults(func=cmd_inspect)
