"""Authoring commands: ``draw`` (a picture of a mechanism or of a mode shape)
and ``new`` (a commented starter file to edit)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from flexnet.cli.common import command, emit, note
from flexnet.cli.options import add_common, load_from_args, parse_assignments
from flexnet.errors import FlexnetError
from flexnet.format import library

__all__ = ["STARTERS", "starter_text"]

_SCHEMA_FILE = "flexnet.schema.json"

#: Starter kind (a file in flexnet/starters/) → degrees of freedom it describes.
STARTERS: dict[str, int] = {"parallelogram": 1, "dpfm": 2, "sr4dof": 4}


def _schema_line(out: Path | None) -> str:
    """The editor hint: a relative path to a ``flexnet.schema.json`` found in
    the output directory or above it, else the bare file name."""
    if out is not None:
        folder = out.resolve().parent
        for candidate in (folder, *folder.parents):
            if (candidate / _SCHEMA_FILE).is_file():
                rel = os.path.relpath(candidate / _SCHEMA_FILE, folder)
                return f"# yaml-language-server: $schema={Path(rel).as_posix()}\n"
    return (
        f"# yaml-language-server: $schema={_SCHEMA_FILE}\n"
        f"# (editors validate and complete this file after `flexnet schema > {_SCHEMA_FILE}`)\n"
    )


def starter_text(kind: str, out: Path | None = None) -> str:
    """The commented starter file ``kind`` (``parallelogram``, ``dpfm``, ``sr4dof``)."""
    return _schema_line(out) + library.starter_text(kind)


@command("new", "write a commented starter mechanism file (parallelogram, dpfm or sr4dof)")
def _new(parser):
    parser.add_argument("kind", choices=sorted(STARTERS), help="which starter")
    parser.add_argument("--out", metavar="FILE", help="file to write (default: print to stdout)")
    parser.add_argument("--force", action="store_true", help="overwrite FILE if it exists")

    def run(args):
        if args.out is None:
            sys.stdout.write(starter_text(args.kind))
            return 0
        out = Path(args.out)
        if out.exists() and not args.force:
            raise FlexnetError(f"{out} already exists; choose another --out or add --force to overwrite it")
        try:
            out.write_text(starter_text(args.kind, out), encoding="utf-8")
        except OSError as exc:
            raise FlexnetError(f"cannot write {out}: {exc.strerror or exc}") from None
        dof = STARTERS[args.kind]
        note(args, f"wrote {out} ({args.kind}, {dof} DOF); next: flexnet info {out}")
        return 0

    return run


def _title(mech, overrides: dict) -> str:
    if not overrides:
        return mech.name
    values = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in overrides.items())
    return f"{mech.name} ({values})"


@command("draw", "draw a mechanism (or a mode shape with --mode) to an image file")
def _draw(parser):
    add_common(parser)
    shown = parser.add_mutually_exclusive_group()
    shown.add_argument(
        "--mode",
        type=int,
        metavar="N",
        help="draw mode N (1 = lowest) as arrows, arcs and a deformed overlay "
        "(rotations to the translations' scale)",
    )
    shown.add_argument(
        "--operating-point",
        action="store_true",
        help="draw the deflected operating point over the mechanism at rest, exaggerated (factor in the title)",
    )
    parser.add_argument(
        "--exaggerate",
        type=float,
        metavar="F",
        help="with --operating-point: multiply displacements and rotations by F "
        "(default: 1, 2 or 5 x 10^k, the largest that keeps the drawing legible)",
    )
    parser.add_argument(
        "--out", metavar="PNG", required=True, help="image to write (.png; .pdf and .svg also work)"
    )
    parser.add_argument("--dpi", type=int, default=150, help="resolution of PNG output (default 150)")

    def run(args):
        from flexnet.viz.drawing import draw_mechanism, drawing_notes, has_positions, save_figure

        if args.exaggerate is not None and not args.operating_point:
            raise FlexnetError("--exaggerate applies to --operating-point only")
        mech = load_from_args(args)
        notes = drawing_notes(mech)
        for text in notes:
            note(args, f"{args.file}: {text}")
        ax = draw_mechanism(
            mech,
            mode=args.mode,
            title=_title(mech, parse_assignments(args.set)),
            operating_point=args.operating_point,
            exaggeration=args.exaggerate,
        )
        out = Path(args.out)
        try:
            save_figure(ax, out, dpi=args.dpi)
        except (OSError, ValueError) as exc:
            raise FlexnetError(f"cannot write {out}: {getattr(exc, 'strerror', None) or exc}") from None
        data = {
            "out": str(out),
            "mode": args.mode,
            "operating_point": args.operating_point,
            "title": ax.get_title(),
            "layout": "file" if has_positions(mech) else "graph",
            "notes": notes,
        }
        emit(args, data, lambda: f"wrote {out}")

    return run
