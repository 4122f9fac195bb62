"""``fe-check``: the lumped model's frequencies (and, for a channel, its
zeros) against corotational beam finite elements (OpenSeesPy), for any
mechanism of parallelograms, DPFMs, beams and springs."""

from __future__ import annotations

import atexit
import math
import os

from flexnet.cli.common import UsageError, command, emit
from flexnet.cli.options import add_common, load_from_args, parse_assignments


def _positive_int(text: str) -> int:
    import argparse

    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _silence_exit_banner() -> None:
    """OpenSees prints "Process 0 Terminating" on stderr when the process ends."""
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)


_BANNER = {"silenced": False}


def _text(result, overrides) -> str:
    from flexnet.model.quantities import MOMENT

    settings = ", ".join(f"{k}={v}" for k, v in overrides.items())
    lines = [
        f"{result.mechanism}{f' ({settings})' if settings else ''}: lumped model vs corotational beam finite elements",
        f"(OpenSeesPy; {result.elements_per_beam} elements per beam, EA/L = {result.axial_stiffness_ratio:g} x 12EI/L^3, "
        f"{result.steps} steps to the operating point)",
        f"{'mode':>4} {'lumped [Hz]':>12} {'FE [Hz]':>12} {'FE mode':>7} {'FE-lumped':>10} {'MAC':>9}",
    ]
    rows = zip(result.lumped_hz, result.fe_hz, result.fe_rank, result.relative_difference, result.mac)
    for k, (f_l, f_fe, rank, rel, mac) in enumerate(rows, start=1):
        lines.append(f"{k:>4} {f_l:>12.4f} {f_fe:>12.4f} {rank:>7} {rel:>+10.4%} {mac:>9.6f}")
    worst = int(abs(result.relative_difference).argmax())
    lines.append(f"largest difference: {result.relative_difference[worst]:+.4%} (mode {worst + 1})")
    beyond = [k + 1 for k, f in enumerate(result.lumped_hz) if f >= result.band_edge_hz]
    if beyond:
        lines.append(
            f"modes {', '.join(map(str, beyond))} lie above {result.band_edge_hz:.6g} Hz, half the first FE mode "
            "the lumped model lacks: beyond the band it describes"
        )
    if result.fe_unpaired_hz.size:
        listed = ", ".join(f"{f:.6g}" for f in result.fe_unpaired_hz)
        lines.append(f"FE modes without a lumped counterpart among them [Hz] (beam-internal): {listed}")
    lines.append(
        f"operating point: largest |FE - lumped| stage displacement {result.displacement_difference:.3g} m"
        + (f", rotation {result.rotation_difference:.3g} rad" if _rotates(result) else "")
    )
    for c, force in result.lumped_holding.items():
        unit = result.units.holding(c)
        what = "moment" if unit == MOMENT else "force"
        lines.append(
            f"holding {what} on {c}: lumped {force:.6g} {unit}, FE {result.fe_holding[c]:.6g} {unit}"
        )
    if not math.isnan(result.next_fe_hz):
        lines.append(
            f"next FE mode: {result.next_fe_hz:.6g} Hz (axial or beam-internal; outside the lumped model)"
        )
    else:
        lines.append("next FE mode: none (the FE model has no mode the lumped model lacks)")
    if result.beam_mass:
        lines.append(f"beams carry {result.beam_mass:.6g} kg in all (consistent mass; full FE pencil)")
    if result.zeros is not None:
        lines += _zeros_text(result.zeros)
    return "\n".join(lines)


def _rotates(result) -> bool:
    """Whether any stage of the compared mechanism rotates (has a ``.theta`` coordinate)."""
    from flexnet.model.quantities import is_rotation

    return any(map(is_rotation, result.lumped_state))


def _hz(z: complex) -> str:
    return f"{z.real:+.4f} {z.imag:+.4f}j"


def _upper(zeros_hz):
    """One of each ± pair: the zeros with Im ≥ 0 (their negatives complete the list)."""
    return [z for z in zeros_hz if z.imag >= 0]


def _counts(classes: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in classes.items() if v) or "none"


def _zeros_text(z) -> list[str]:
    fe = z.fe
    lines = [
        f"zeros {z.input} -> {z.output} [Hz] in the lumped band |s|/2pi < {fe.band_edge_hz:.6g} Hz "
        f"(+/- each, Im >= 0 shown; FE pencil {'condensed onto the stages' if fe.condensed else 'over every DOF'}):",
        f"  lumped: {', '.join(_hz(s) for s in _upper(z.lumped_zeros_hz)) or 'none'}",
        f"  FE:     {', '.join(_hz(s) for s in _upper(fe.zeros_hz)) or 'none'}",
        f"  CNMP zeros: lumped {z.lumped_classes['CNMP']}, FE {fe.cnmp}",
        *(
            [f"  lumped zeros beyond the band: {', '.join(_hz(s) for s in _upper(z.lumped_beyond_band_hz))}"]
            if z.lumped_beyond_band_hz.size
            else []
        ),
        f"FE zeros beyond the band up to {fe.limit_hz:.4g} Hz (beam-internal): {_counts(fe.internal_classes)}",
    ]
    if fe.cancelled_hz.size:
        lines.append(
            f"  FE zeros on FE poles (cancelled modes): {', '.join(_hz(s) for s in _upper(fe.cancelled_hz))}"
        )
    lowest = sorted(_upper(fe.internal_zeros_hz), key=abs)[:6]
    if lowest:
        lines.append(f"  lowest: {', '.join(_hz(s) for s in lowest)}")
    if fe.beyond_limit:
        lines.append(f"  and {fe.beyond_limit} FE zeros (in u = s^2) beyond {fe.limit_hz:.4g} Hz, not listed")
    return lines


@command(
    "fe-check", "compare the lumped frequencies with a corotational beam finite-element model (OpenSeesPy)"
)
def _fe_check(parser):
    from flexnet.checks.fe.model import AXIAL_STIFFNESS_RATIO, ELEMENTS_PER_BEAM
    from flexnet.checks.fe.statics import LOAD_STEPS

    add_common(parser)
    parser.add_argument(
        "--elements-per-beam",
        type=_positive_int,
        default=ELEMENTS_PER_BEAM,
        metavar="N",
        help=f"corotational elements per beam (default {ELEMENTS_PER_BEAM})",
    )
    parser.add_argument(
        "--steps",
        type=_positive_int,
        default=LOAD_STEPS,
        metavar="N",
        help=f"displacement-control steps to the operating point (default {LOAD_STEPS})",
    )
    parser.add_argument(
        "--axial-stiffness-ratio",
        type=float,
        default=AXIAL_STIFFNESS_RATIO,
        metavar="R",
        help=f"beam EA/L over its transverse stiffness 12EI/L^3 (default {AXIAL_STIFFNESS_RATIO:g})",
    )
    parser.add_argument(
        "--input", metavar="NAME", help="also compare the zeros of the channel INPUT -> OUTPUT"
    )
    parser.add_argument("--output", metavar="NAME", help="output of the channel (with --input)")

    def run(args):
        from flexnet.checks.fe.compare import compare_frequencies
        from flexnet.checks.fe.model import opensees

        if (args.input is None) != (args.output is None):
            raise UsageError("fe-check: give --input and --output together")
        mech = load_from_args(args)
        if args.input is not None:
            model = mech.linearize()
            model.input_vector(args.input)  # unknown channel names end here, before any FE work
            model.output_row(args.output)
        opensees()  # a clear error (exit 2) before any work if OpenSeesPy is missing
        if not _BANNER["silenced"]:
            atexit.register(_silence_exit_banner)
            _BANNER["silenced"] = True
        result = compare_frequencies(
            mech,
            elements_per_beam=args.elements_per_beam,
            axial_stiffness_ratio=args.axial_stiffness_ratio,
            steps=args.steps,
            input=args.input,
            output=args.output,
        )
        emit(args, result.as_dict(), lambda: _text(result, parse_assignments(args.set)))

    return run
