"""``flexnet symbolic``: the closed-form M, K, Q and c of a mechanism (sympy)."""

from __future__ import annotations

from flexnet.cli.common import command, emit, note
from flexnet.cli.options import add_common, load_from_args

#: Same choices as flexnet.checks.symbolic.COUPLING_MODES / AXIAL_FORCE_MODES (kept
#: here so that building the parser does not import sympy).
COUPLINGS = ("auto", "shared", "per-flexure", "deflections")
AXIAL_FORCES = ("auto", "symbols", "none")


def _symbolic_module():
    from flexnet.errors import require

    require("sympy", "the symbolic model")
    from flexnet.checks import symbolic

    return symbolic


def _symbol_rows(model, values) -> dict[str, dict]:
    """Symbol name → meaning, SI unit and value at the file's operating point."""
    rows = {}
    for symbol in model.symbols:
        meaning, unit = model.meanings.get(symbol, ("", ""))
        rows[symbol.name] = {"meaning": meaning, "unit": unit, "value": values.get(symbol)}
    return rows


def _legend(rows: dict[str, dict], comment: str = "") -> list[str]:
    width = max((len(n) for n in rows), default=0)
    lines = [f"{comment}symbols (value at this file's operating point):"]
    for name, row in rows.items():
        unit = f" [{row['unit']}]" if row["unit"] else ""
        value = f" = {row['value']:.6g}" if row["value"] is not None else ""
        lines.append(f"{comment}  {name:<{width}}  {row['meaning']}{unit}{value}")
    return lines


def _text(model, rows, latex: bool) -> str:
    comment = "% " if latex else ""
    head = _legend(rows, comment) + [f"{comment}note: {n}" for n in model.notes]
    body = model.latex() if latex else model.pretty()
    return "\n".join(head) + "\n\n" + body


def _data(model, rows, sp) -> dict:
    def strings(matrix):
        return [[sp.sstr(v) for v in matrix.row(i)] for i in range(matrix.rows)]

    return {
        "name": model.name,
        "independent": model.independent,
        "symbols": rows,
        "couplings": {n: sp.sstr(v) for n, v in model.couplings.items()},
        "axial_forces": {n: sp.sstr(v) for n, v in model.axial_forces.items()},
        "notes": model.notes,
        "M": strings(model.M),
        "K": strings(model.K),
        "inputs": {n: [sp.sstr(v) for v in q] for n, q in model.inputs.items()},
        "outputs": {n: [sp.sstr(v) for v in c] for n, c in model.outputs.items()},
        "latex": {k: sp.latex(m, symbol_names=model.latex_names) for k, m in model.matrices().items()},
        "units": {"M": "kg", "K": "N/m", "inputs": "N per N (generalized force)", "outputs": "m per m"},
    }


@command("symbolic", "closed-form M, K, Q and c in named symbols (the paper's eq. (5) for sr4dof)")
def _symbolic(parser):
    add_common(parser)
    parser.add_argument("--latex", action="store_true", help="print LaTeX instead of unicode text")
    parser.add_argument(
        "--couplings",
        choices=COUPLINGS,
        default="auto",
        help="one shared coupling a where every flexure deflects alike (auto), one per flexure, "
        "or the deflections t [m] themselves",
    )
    parser.add_argument(
        "--axial-forces",
        choices=AXIAL_FORCES,
        default="auto",
        help="load-stiffening term: symbols only where the operating point's axial force is nonzero "
        "(auto), for every flexure, or none (the paper's linearize-at-the-onset model)",
    )

    def run(args):
        symbolic = _symbolic_module()
        import sympy as sp

        mech = load_from_args(args)
        model = symbolic.symbolic_model(mech, couplings=args.couplings, axial_forces=args.axial_forces)
        for w in mech.operating_point().warnings:
            note(args, f"warning: {w}")
        rows = _symbol_rows(model, model.values(mech))
        emit(args, _data(model, rows, sp), lambda: _text(model, rows, args.latex))

    return run
