"""What every ``flexnet`` command shares: the registry of subcommands, the
usage error, and how results and remarks are printed.

Command modules register themselves with :func:`command`; they never import
:mod:`flexnet.cli.app`, which builds the parser from the registry.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

from flexnet.errors import FlexnetError

__all__ = ["COMMANDS", "command", "UsageError", "emit", "note"]

COMMANDS: dict[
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
        COMMANDS[name] = (configure, None, help)
        return configure

    return register


class UsageError(FlexnetError):
    """A bad command-line flag or value."""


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
