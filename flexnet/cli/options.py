"""The flags commands share and how they are read: FILE, ``--set``, ``--json``,
channels (``--input``/``--output``, single or a square set), numbers with
units, ranges (``NAME=START:STOP:N``) and distributions.

Values on flags follow the file's rules: a quantity with units is converted
to SI and checked against its parameter's dimension, a bare number is SI.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

from flexnet.cli.common import UsageError, note

if TYPE_CHECKING:
    import numpy as np

    from flexnet.format.units import Dimension

__all__ = [
    "add_common",
    "add_channel",
    "load_from_args",
    "parse_assignments",
    "flag_number",
    "bare_si_note",
    "channel_names",
    "channel_set",
    "is_set",
    "Range",
    "Distribution",
    "parse_range",
    "parse_ranges",
    "parse_distribution",
    "check_given",
    "BARE_IS_SI",
]


def parse_assignments(items: Sequence[str] | None, flag: str = "--set") -> dict[str, str | float]:
    """``NAME=VALUE`` pairs → dict (VALUE kept as text unless a plain number:
    a quantity such as ``50mm`` or an expression, checked when the file is
    built, like the file's own values)."""
    out: dict[str, str | float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise UsageError(f"{flag} expects NAME=VALUE, got `{item}`")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            out[name.strip()] = value.strip()
    return out


def add_common(
    parser: argparse.ArgumentParser, file: bool = True, json_flag: bool = True, setters: bool = True
) -> None:
    """FILE, --set, --json."""
    if file:
        parser.add_argument("file", metavar="FILE", help="mechanism YAML file")
    if setters:
        parser.add_argument(
            "--set",
            dest="set",
            action="append",
            metavar="NAME=VALUE",
            default=[],
            help="override a parameter (repeatable); VALUE is a quantity with units (L=50mm), "
            "an expression over parameters, or a bare number, SI in the parameter's dimension "
            "(L=0.05 is 0.05 m where the file gives L in mm or uses it as a length)",
        )
    if json_flag:
        parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


def load_from_args(args: argparse.Namespace, **extra: Any):
    """The mechanism named by ``args.file`` with ``--set`` overrides applied."""
    from flexnet.model.mechanism import load

    sets = parse_assignments(getattr(args, "set", []))
    mech = load(args.file, **{**sets, **extra})
    for name, value in sets.items():
        if isinstance(value, float):
            bare_si_note(args, mech, name, [value], f"--set {name}={value:g}")
    return mech


def flag_number(text: str, flag: str, item: str) -> tuple[float, Dimension | None]:
    """A number on a flag: bare (SI, dimension None) or a quantity (``45mm``):
    its value [SI] and :class:`flexnet.format.units.Dimension`."""
    from flexnet.format.expressions import ExpressionError, quantity

    try:
        return float(text), None
    except ValueError:
        pass
    try:
        given = quantity(text)
    except ExpressionError as exc:
        raise UsageError(f"{flag}: {exc} in `{item}`") from None
    if given is None:
        raise UsageError(f"{flag} expects numbers, bare or with units (45mm), got `{text}` in `{item}`")
    return given


def bare_si_note(args: argparse.Namespace, mech, name: str, values, origin: str) -> None:
    """Remark that bare values are SI when ``values`` read in the unit the file
    gives ``name`` in would be nearer the file's value than in SI: with
    ``L: 47.5 mm``, ``--grid L=40:50:3`` runs from 40 m to 50 m."""
    import math

    from flexnet.format.expressions import ExpressionError, match_quantity, quantity
    from flexnet.format.units import unit_si

    declared = mech.spec.parameters.get(name) if mech.spec is not None else None
    try:
        given = quantity(declared) if isinstance(declared, str) else None
    except ExpressionError:
        return
    largest = max((abs(v) for v in values), default=0.0)
    if given is None or given[0] == 0 or largest == 0:
        return
    unit = match_quantity(declared).group(2).strip()
    factor = unit_si(unit)[0]
    if abs(math.log10(largest * factor / abs(given[0]))) >= abs(math.log10(largest / abs(given[0]))):
        return
    si = f" {given[1].si}" if given[1].si else ""
    shown = " to ".join(dict.fromkeys(f"{v:g}" for v in (min(values), max(values))))
    note(
        args,
        f"{origin}: a bare value is SI, so `{name}` is {shown}{si}; the file gives `{name}` "
        f"in {unit} (write the unit, as in {name}={max(values):g}{unit.replace(' ', '')}, to mean {unit})",
    )


def add_channel(parser) -> None:
    """--input and --output: one channel, or square sets (``Fx,Fy``)."""
    parser.add_argument(
        "--input",
        required=True,
        metavar="IN",
        help="input (force) name, or IN1,IN2,... for a square MIMO set",
    )
    parser.add_argument(
        "--output", required=True, metavar="OUT", help="output (displacement) name, or OUT1,OUT2,..."
    )


def channel_names(text: str, flag: str) -> list[str]:
    """``"Fx,Fy"`` → ``["Fx", "Fy"]`` (names stripped, none empty or repeated)."""
    names = [part.strip() for part in text.split(",")]
    if not all(names):
        raise UsageError(f"{flag} expects NAME or NAME,NAME,..., got `{text}`")
    if len(set(names)) != len(names):
        raise UsageError(f"{flag} lists a name twice: `{text}`")
    return names


def channel_set(args) -> tuple[str | list[str], str | list[str]]:
    """The channel of ``--input``/``--output``: two names, or two equal-length lists."""
    inputs, outputs = channel_names(args.input, "--input"), channel_names(args.output, "--output")
    if len(inputs) == len(outputs) == 1:
        return inputs[0], outputs[0]
    if len(inputs) != len(outputs):
        raise UsageError(
            f"--input and --output must name as many channels (a square set), got {len(inputs)} inputs "
            f"({args.input}) and {len(outputs)} outputs ({args.output})"
        )
    return inputs, outputs


def is_set(args) -> bool:
    """Whether ``--input``/``--output`` name a MIMO set."""
    return not isinstance(channel_set(args)[0], str)


_DIST = re.compile(r"^\s*(normal|uniform)\s*\(\s*([^,()]+?)\s*,\s*([^,()]+?)\s*\)\s*$")


#: What a bare value on a study flag means (for the help texts).
BARE_IS_SI = (
    "START and STOP may carry units (L=45mm:50mm:3); bare numbers are SI in the "
    "parameter's dimension (L=0.045:0.05:3 is in metres, Y1o=0:0.1:21 a fraction)"
)


class Range(NamedTuple):
    """``NAME=START:STOP:N``: N values [SI] from START to STOP inclusive, the
    dimension their units give (None: bare, SI) and the flag as given."""

    name: str
    values: np.ndarray
    dimension: Dimension | None
    origin: str


class Distribution(NamedTuple):
    """``NAME=normal(MEAN,SD)`` or ``NAME=uniform(LOW,HIGH)``, a and b in SI."""

    name: str
    kind: str
    a: float
    b: float
    dimension: Dimension | None
    origin: str


def _pair(first: str, second: str, flag: str, text: str) -> tuple[float, float, Dimension | None]:
    """Two flag values [SI], both with units of one dimension or both bare."""
    (a, da), (b, db) = flag_number(first, flag, text), flag_number(second, flag, text)
    if (da is None) != (db is None):
        raise UsageError(f"{flag}: give both values with units or neither (a bare value is SI), got `{text}`")
    if da != db:
        raise UsageError(
            f"{flag}: `{first}` is {da.describe()} but `{second}` is {db.describe()} in `{text}`"
        )
    return a, b, da


def parse_range(text: str, flag: str) -> Range:
    """``NAME=START:STOP:N`` → :class:`Range` (START and STOP bare [SI] or with units)."""
    import numpy as np

    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise UsageError(f"{flag} expects NAME=START:STOP:N, got `{text}`")
    try:
        count = int(parts[2])
    except ValueError:
        raise UsageError(f"{flag} expects a whole number N in NAME=START:STOP:N, got `{text}`") from None
    start, stop, dimension = _pair(parts[0], parts[1], flag, text)
    if count < 1:
        raise UsageError(f"{flag}: N must be at least 1, got `{text}`")
    return Range(name.strip(), np.linspace(start, stop, count), dimension, f"{flag} {text.strip()}")


def parse_distribution(text: str) -> Distribution:
    """``NAME=normal(MEAN,SD)`` or ``NAME=uniform(LOW,HIGH)`` → :class:`Distribution`."""
    name, sep, spec = text.partition("=")
    match = _DIST.match(spec) if sep and name.strip() else None
    if match is None:
        raise UsageError(f"--random expects NAME=normal(MEAN,SD) or NAME=uniform(LOW,HIGH), got `{text}`")
    kind = match.group(1)
    a, b, dimension = _pair(match.group(2), match.group(3), "--random", text)
    if kind == "normal" and b < 0:
        raise UsageError(f"--random: the standard deviation must be non-negative, got `{text}`")
    if kind == "uniform" and b < a:
        raise UsageError(f"--random: uniform needs LOW <= HIGH, got `{text}`")
    return Distribution(name.strip(), kind, a, b, dimension, f"--random {text.strip()}")


def parse_ranges(items, flag) -> dict[str, Range]:
    """Each ``NAME=START:STOP:N`` of a repeated flag, by name (a name given twice is an error)."""
    out: dict[str, Range] = {}
    for item in items or []:
        given = parse_range(item, flag)
        if given.name in out:
            raise UsageError(f"{flag}: `{given.name}` given twice")
        out[given.name] = given
    return out


def check_given(args, mech, given, flag) -> None:
    """The parameters of study flags (:class:`Range`, :class:`Distribution`)
    exist, their units agree with every use the file makes of them, and a
    note says so when bare values look like numbers in the file's unit."""
    from flexnet.model.graph import check_given_dimensions

    for g in given:
        if g.name not in mech.parameters:
            raise UsageError(
                f"{flag}: no parameter `{g.name}` (declared: {', '.join(sorted(mech.parameters))})"
            )
    dimensions = {g.name: (g.dimension, f"given by `{g.origin}`") for g in given if g.dimension is not None}
    if dimensions:
        check_given_dimensions(mech.data, dimensions)
    for g in given:
        if g.dimension is None:
            values = g.values if isinstance(g, Range) else (g.a, g.b)
            bare_si_note(args, mech, g.name, values, g.origin)


#: The help of --random, shared by the commands that take it.
RANDOM_HELP = (
    "random parameter, DIST normal(MEAN,SD) or uniform(LOW,HIGH) (repeatable; instead of --grid); "
    "both values with units (normal(50mm,0.5mm)) or both bare, SI in the parameter's dimension"
)


def add_points(parser, grid_help: str, samples_default: int) -> None:
    """``--grid``, ``--random``, ``--samples`` and ``--seed``: the points of a study."""
    parser.add_argument(
        "--grid", action="append", default=[], metavar="NAME=START:STOP:N", help=f"{grid_help}; {BARE_IS_SI}"
    )
    parser.add_argument("--random", action="append", default=[], metavar="NAME=DIST", help=RANDOM_HELP)
    add_samples(parser, samples_default)


def add_samples(parser, samples_default: int) -> None:
    """``--samples N`` and ``--seed S``."""
    parser.add_argument(
        "--samples",
        type=int,
        default=samples_default,
        metavar="N",
        help=f"random samples (default {samples_default})",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")


def random_samples(randoms, count: int, seed: int) -> dict:
    """``count`` draws of each --random parameter [SI]."""
    import numpy as np

    rng = np.random.default_rng(seed)
    return {
        r.name: rng.normal(r.a, r.b, count) if r.kind == "normal" else rng.uniform(r.a, r.b, count)
        for r in randoms
    }
