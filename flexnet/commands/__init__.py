"""Subcommands of the ``flexnet`` CLI, one module per family; importing
this package registers them all with :func:`flexnet.cli.command`."""

from . import authoring, control, dynamics, fe_check, report, structure, studies, symbolic  # noqa: F401
