"""The ``flexnet`` command line (presentation only; no physics here).

Every command that prints data accepts ``--json``; user errors end with exit
status 2 and one message naming the file and the field.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from flexnet import __version__
from flexnet.errors import FlexnetError

if TYPE_CHECKING:
    from flexnet.format.units import Dimension

__all__ = [
    "main",
    "command",
    "build_parser",
    "load_from_args",
    "emit",
    "note",
    "UsageError",
    "flag_number",
    "bare_si_note",
]

_COMMANDS: dict[
    str, tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int | None], str]
] = {}


def command(name: str, help: str):
    """Register ``configure(parser)`` / ``run(args)`` as a subcommand.

    Use as a decorator on a configure function that returns the runner::

        @command("info", "describe a mechanism")
        def _info(parser):
            parser.add_argument(...)
            return run_info
    """

    def register(configure):
        _COMMANDS[name] = (configure, None, help)
        return configure

    return register


class UsageError(FlexnetError):
    """A bad command-line flag or value."""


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


def emit(args: argparse.Namespace, data: dict[str, Any], text: Callable[[], str]) -> None:
    """Print ``data`` as JSON with --json, else the human text."""
    if getattr(args, "json", False):
        import json

        from flexnet.viz.jsonable import to_jsonable

        json.dump(to_jsonable(data), sys.stdout, indent=2)
        sys.stdout.write("\n")
    elif not getattr(args, "quiet", False):
        print(text())


def note(args: argparse.Namespace, message: str) -> None:
    """A remark on stderr (silenced by --quiet)."""
    if not getattr(args, "quiet", False):
        print(f"flexnet: {message}", file=sys.stderr)


#: Order of the commands in ``flexnet --help``: the main job, structure, dynamics, studies, checks.
_ORDER = [
    "reproduce",
    "report",
    "info",
    "matrices",
    "check",
    "schema",
    "new",
    "draw",
    "modes",
    "zeros",
    "bode",
    "limits",
    "sweep",
    "veering",
    "tolerance",
    "design-asymmetry",
    "symbolic",
    "fe-check",
]


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The ``flexnet`` parser.

    Every subcommand is listed; only those named in ``argv`` get their
    arguments (configuring one may import what it needs, e.g. the FE module
    for its defaults), so ``flexnet --help`` and one command start fast.
    Without ``argv`` every subcommand is configured.
    """
    from flexnet.cli import authoring, control, dynamics, fe_check, report, structure, studies, symbolic  # noqa: F401

    wanted = None if argv is None else set(argv)

    parser = argparse.ArgumentParser(
        prog="flexnet",
        description="Dynamics of precision flexure mechanisms: modes, zeros and CNMP analysis from YAML.",
    )
    parser.add_argument("--version", action="version", version=f"flexnet {__version__}")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-q", "--quiet", action="store_true", help="print only results and errors")
    verbosity.add_argument("-v", "--verbose", action="store_true", help="print progress and remarks")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in sorted(_COMMANDS, key=lambda n: (_ORDER.index(n) if n in _ORDER else len(_ORDER), n)):
        configure, _, help_text = _COMMANDS[name]
        p = sub.add_parser(name, help=help_text, description=help_text)
        if wanted is None or name in wanted:
            p.set_defaults(_run=configure(p))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``flexnet`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        code = args._run(args)
    except FlexnetError as exc:
        if exc.file is None and isinstance(getattr(args, "file", None), str):
            exc.file = args.file
        print(f"flexnet: error: {exc.describe()}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("flexnet: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
