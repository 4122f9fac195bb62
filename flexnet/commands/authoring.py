"""Authoring commands: ``draw`` (a picture of a mechanism or of a mode shape)
and ``new`` (a commented starter file to edit)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ..cli import add_common, command, emit, load_from_args, note, parse_assignments
from ..errors import FlexnetError

__all__ = ["STARTERS", "starter_text"]

_SCHEMA_FILE = "flexnet.schema.json"

_PARALLELOGRAM = """\
# A single parallelogram flexure guiding one stage (flexnet starter).
#
# Two parallel beams of length L join the stage to ground.  The stage moves
# freely across the beams (Y here, stiffness k) and, by the arc-length law
# d.r = -(3/5) t^2 / L, is pulled back along them (X) as it does: 2 coordinates,
# 1 constraint, 1 degree of freedom.
#
# Try:  flexnet info FILE ; flexnet modes FILE ; flexnet draw FILE --out stage.png
name: parallelogram
description: One stage guided in Y by a parallelogram flexure to ground

parameters:            # numbers are SI; strings may carry units or use earlier parameters
  L: 47.5 mm           # beam length
  T: 0.625 mm          # beam thickness (in the plane)
  H: 25 mm             # beam height (out of the plane)
  E: 69 GPa            # Young's modulus (aluminium)
  nu: 0.33             # Poisson's ratio
  m: 0.284             # stage mass [kg]
  Yo: 0.0              # operating point: stage Y as a fraction of L

stages:
  stage: {mass: m, position: [0, 0], label: guided stage}   # position [m] is for drawings only

elements:
  # Beams from ground to the stage along +x.  `beam:` gives the geometry; the
  # transverse stiffness is then 2 * 12 E' I / L^3 with the plate modulus
  # E' = E/(1-nu^2) (write `stiffness: ...` in N/m instead to give it directly).
  - type: parallelogram
    name: flexure
    from: ground
    to: stage
    direction: +x
    length: L
    beam: {thickness: T, height: H, E: E, nu: nu}

inputs:
  F: {stage: stage, direction: +y}     # force on the stage [N]
outputs:
  Y: {stage: stage, direction: +y}     # stage motion across the beams [m]
  X: {stage: stage, direction: +x}     # parasitic motion along the beams [m]

operating_point:
  prescribed:
    - {coordinate: stage.y, value: "Yo*L"}   # held by a force on stage.y
"""

_DPFM = """\
# A double parallelogram flexure module (DPFM) guiding a primary stage in Y
# (flexnet starter).
#
# primary p --(beams along +x)--> secondary s --(beams along -x)--> ground.
# The secondary stage sits at the folded end; it halves the stiffness (k/2)
# and cancels the parasitic X motion of p to first order, but it is one more
# degree of freedom: a light stage that resonates near 150 Hz.
# 4 coordinates, 2 constraints, 2 degrees of freedom.
#
# Try:  flexnet info FILE ; flexnet matrices FILE ; flexnet modes FILE
name: dpfm
description: One DPFM guiding a primary stage in Y

parameters:
  L: 47.5 mm             # beam length
  E: 69 GPa              # Young's modulus (aluminium)
  nu: 0.33               # Poisson's ratio
  I: 0.509 mm^4          # second moment of area of one beam, H*T^3/12
  # Transverse stiffness of one parallelogram (two beams), plate modulus E/(1-nu^2):
  k: "24*E/(1-nu**2)*I/L**3"
  m_primary: 0.284       # [kg]
  m_secondary: 0.018     # [kg]
  Yo: 0.05               # operating point: Y of the primary stage as a fraction of L

stages:
  p: {mass: m_primary, position: [0, 0], label: primary}
  s: {mass: m_secondary, position: ["1.285*L", "-0.55*L"], label: secondary}

elements:
  # Expands to two parallelograms: d.ps (p -> s along +x) and d.sr (s -> ground along -x).
  - {type: dpfm, name: d, primary: p, secondary: s, reference: ground, direction: +x, length: L, stiffness: k}

inputs:
  Fy: {stage: p, direction: +y}      # drive force on the primary stage [N]
outputs:
  Yp: {stage: p, direction: +y}      # primary stage motion [m]

operating_point:
  prescribed:
    - {coordinate: p.y, value: "Yo*L"}   # linearize about p.y = Yo*L, held by a force on p.y

independent: [p.y, s.y]   # preferred independent coordinates (optional)
"""

_SR4DOF = """\
# The simple representative 4-DOF flexure mechanism, SR4DOF (flexnet starter;
# Cui, Okwudire & Awtar 2017, Fig. 3).
#
# Motion stage 1 hangs between two DPFMs (secondary stages 2 and 3) whose
# other ends are intermediate stages 4 and 5.  Stages 4 and 5 ride on X
# bearings (their Y is fixed) and are held by springs k4, k5.  A force P on
# stage 4 drives the motion stage in X; at a Y operating point Y1o the beams
# couple X and Y, and the channel P -> X1 can have complex non-minimum-phase
# (CNMP) zeros when the secondary masses differ (dm23 > 0).
# 8 coordinates - 4 constraints = 4 degrees of freedom (x1, y1, y2, y3).
#
# Try:  flexnet modes FILE --set Y1o=0.05
#       flexnet zeros FILE --input P --output X1 --set dm23=0.05
#       flexnet draw FILE --mode 3 --out mode3.png
name: sr4dof
description: Simple representative 4-DOF XY flexure mechanism (starter)

parameters:
  L: 47.5 mm            # beam length
  E: 69 GPa             # Young's modulus (aluminium)
  nu: 0.33              # Poisson's ratio
  I: 0.509 mm^4         # second moment of area of one beam
  k: "24*E/(1-nu**2)*I/L**3"   # parallelogram transverse stiffness, plate modulus [N/m]
  m_secondary: 0.018    # nominal secondary stage mass [kg]
  k_bearing: 4.4 kN/m   # springs on the intermediate stages
  Y1o: 0.05             # operating point: Y of stage 1 as a fraction of L
  dm23: 0.0             # mass asymmetry m2/m3 - 1

stages:                 # positions [m] only place the drawing
  "1": {mass: 0.284, position: [0, 0], label: motion stage}
  "2": {mass: "m_secondary*(1+dm23)", position: ["-1.285*L", "-0.37*L"], label: secondary}
  "3": {mass: m_secondary, position: ["1.285*L", "-0.37*L"], label: secondary}
  "4": {mass: 0.177, fixed: [y], position: ["-0.5*L", "-0.74*L"], label: intermediate}
  "5": {mass: 0.177, fixed: [y], position: ["0.5*L", "-0.74*L"], label: intermediate}

elements:
  # DPFM 1-2-4: stage 1 -> secondary 2 along -x, then 2 -> stage 4 along +x
  - {type: parallelogram, name: "12", from: "1", to: "2", direction: -x, length: L, stiffness: k}
  - {type: parallelogram, name: "24", from: "2", to: "4", direction: +x, length: L, stiffness: k}
  # DPFM 1-3-5: stage 1 -> secondary 3 along +x, then 3 -> stage 5 along -x
  - {type: parallelogram, name: "13", from: "1", to: "3", direction: +x, length: L, stiffness: k}
  - {type: parallelogram, name: "35", from: "3", to: "5", direction: -x, length: L, stiffness: k}
  # springs from the intermediate stages to ground, acting along x
  - {type: spring, name: k4, from: "4", axis: x, stiffness: k_bearing}
  - {type: spring, name: k5, from: "5", axis: x, stiffness: k_bearing}

inputs:
  P: {stage: "4", direction: +x}     # X force on stage 4 [N]
outputs:
  X1: {stage: "1", direction: +x}    # X displacement of stage 1 [m]

operating_point:
  prescribed:
    - {coordinate: 1.y, value: "Y1o*L"}   # held by a force on 1.y

independent: [1.x, 1.y, 2.y, 3.y]
"""

#: Starter name → (YAML text, degrees of freedom it describes).
STARTERS: dict[str, tuple[str, int]] = {
    "parallelogram": (_PARALLELOGRAM, 1),
    "dpfm": (_DPFM, 2),
    "sr4dof": (_SR4DOF, 4),
}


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
    return _schema_line(out) + STARTERS[kind][0]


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
        dof = STARTERS[args.kind][1]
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
    parser.add_argument(
        "--mode", type=int, metavar="N", help="draw mode N (1 = lowest) as arrows and a deformed overlay"
    )
    parser.add_argument(
        "--out", metavar="PNG", required=True, help="image to write (.png; .pdf and .svg also work)"
    )
    parser.add_argument("--dpi", type=int, default=150, help="resolution of PNG output (default 150)")

    def run(args):
        from ..plots import LAYOUT_NOTE, draw_mechanism, has_positions, save_figure

        mech = load_from_args(args)
        if not has_positions(mech):
            note(args, f"{args.file}: {LAYOUT_NOTE}")
        ax = draw_mechanism(mech, mode=args.mode, title=_title(mech, parse_assignments(args.set)))
        out = Path(args.out)
        try:
            save_figure(ax, out, dpi=args.dpi)
        except (OSError, ValueError) as exc:
            raise FlexnetError(f"cannot write {out}: {getattr(exc, 'strerror', None) or exc}") from None
        data = {
            "out": str(out),
            "mode": args.mode,
            "title": ax.get_title(),
            "layout": "file" if has_positions(mech) else "graph",
        }
        emit(args, data, lambda: f"wrote {out}")

    return run
