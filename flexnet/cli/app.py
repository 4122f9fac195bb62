"""The ``flexnet`` command line (presentation only; no physics here): the
parser and the entry point of the console script.

Every command that prints data accepts ``--json``; user errors end with exit
status 2 and one message naming the file and the field.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from flexnet import __version__
from flexnet.cli.common import COMMANDS
from flexnet.errors import FlexnetError

__all__ = ["main", "build_parser"]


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
    "statics",
    "stiffness",
    "range",
    "buckling",
    "sweep",
    "veering",
    "tolerance",
    "design-asymmetry",
    "sensitivity",
    "identify",
    "optimize",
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
    from flexnet.cli import (  # noqa: F401
        authoring,
        control,
        design,
        dynamics,
        fe_check,
        report,
        statics,
        structure,
        studies,
        symbolic,
    )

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
    for name in sorted(COMMANDS, key=lambda n: (_ORDER.index(n) if n in _ORDER else len(_ORDER), n)):
        configure, _, help_text = COMMANDS[name]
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
