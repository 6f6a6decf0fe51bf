"""``ibis-pin`` command line: thin wiring of the package's functions, nothing else."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from ibis_pin.exceptions import IbisPinError


def _cmd_info(args: argparse.Namespace) -> int:
    from ibis_pin.info import bird_info, format_info

    info = bird_info(args.params)
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from ibis_pin.urdf import write_urdf

    written = write_urdf(args.out, args.params)
    print(f"wrote {written[0]} and {len(written) - 1} meshes in {written[1].parent}")
    return 0


def _cmd_muscle_curves(args: argparse.Namespace) -> int:
    from ibis_pin.muscle_curves import write_muscle_curves

    written = write_muscle_curves(args.out, args.params)
    print(f"wrote {len(written)} files in {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ibis-pin``."""
    parser = argparse.ArgumentParser(
        prog="ibis-pin",
        description="A bird in flapping flight as a musculoskeletal multibody system (Pinocchio).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("info", help="masses, DOFs, muscles and derived quantities of the bird")
    p.add_argument("--params", type=Path, default=None, help="parameter file (default: Northern Bald Ibis)")
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("urdf", help="write the bird's URDF (and its meshes beside it)")
    p.add_argument("--params", type=Path, default=None, help="parameter file (default: Northern Bald Ibis)")
    p.add_argument("--out", type=Path, required=True, help="URDF file to write")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("muscle-curves", help="muscle model curves (thesis Figs. 4.7-4.12, 4.15-4.19) and CSVs")
    p.add_argument("--params", type=Path, default=None, help="parameter file (default: Northern Bald Ibis)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=_cmd_muscle_curves)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ibis-pin`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except IbisPinError as exc:
        print(f"ibis-pin {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
