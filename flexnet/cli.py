"""The ``flexnet`` command line (presentation only; no physics here).

Every command that prints data accepts ``--json``; user errors end with exit
status 2 and one message naming the file and the field.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import __version__
from .errors import FlexnetError

__all__ = ["main", "command", "load_from_args", "emit"]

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
    """``NAME=VALUE`` pairs → dict (VALUE kept as text unless a plain number)."""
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
            help="override a parameter (repeatable); VALUE is SI or an expression",
        )
    if json_flag:
        parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


def load_from_args(args: argparse.Namespace, **extra: Any):
    """The mechanism named by ``args.file`` with ``--set`` overrides applied."""
    from .mechanism import load

    return load(args.file, **{**parse_assignments(getattr(args, "set", [])), **extra})


def to_jsonable(value: Any) -> Any:
    """numpy arrays, complex numbers and non-finite floats → JSON values."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (complex, np.complexfloating)):
        return {"re": to_jsonable(value.real), "im": to_jsonable(value.imag)}
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def emit(args: argparse.Namespace, data: dict[str, Any], text: Callable[[], str]) -> None:
    """Print ``data`` as JSON with --json, else the human text."""
    if getattr(args, "json", False):
        json.dump(to_jsonable(data), sys.stdout, indent=2)
        sys.stdout.write("\n")
    elif not getattr(args, "quiet", False):
        print(text())


def note(args: argparse.Namespace, message: str) -> None:
    """A remark on stderr (silenced by --quiet)."""
    if not getattr(args, "quiet", False):
        print(f"flexnet: {message}", file=sys.stderr)


def matrix_text(name: str, matrix: np.ndarray, labels: Sequence[str], unit: str) -> str:
    """A labelled matrix as aligned text."""
    width = max(12, *(len(label) + 1 for label in labels))
    head = f"{name} [{unit}]\n" + " " * width + "".join(f"{label:>{width}}" for label in labels)
    rows = [
        f"{label:<{width}}" + "".join(f"{v:>{width}.6g}" for v in row) for label, row in zip(labels, matrix)
    ]
    return "\n".join([head, *rows])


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
    "sweep",
    "veering",
    "tolerance",
    "design-asymmetry",
    "symbolic",
    "fe-check",
]


def build_parser() -> argparse.ArgumentParser:
    from . import commands  # noqa: F401  (registers the subcommands)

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
        p.set_defaults(_run=configure(p))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``flexnet`` console script."""
    parser = build_parser()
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
