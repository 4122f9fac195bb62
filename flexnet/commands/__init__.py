"""Subcommands of the ``flexnet`` CLI, one module per family; importing
this package registers them all with :func:`flexnet.cli.command`."""

from . import authoring, dynamics, structure, studies  # noqa: F401
from . import symbolic  # noqa: F401
