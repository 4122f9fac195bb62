"""Subcommands of the ``flexnet`` CLI, one module per family; importing
this package registers them all with :func:`flexnet.cli.command`."""

from . import authoring, dynamics, structure, studies  # noqa: F401
from . import fe_check as fe_check  # noqa: F401  (registers `flexnet fe-check`)
from . import symbolic as symbolic  # noqa: F401  (registers `flexnet symbolic`)
from . import report as report  # noqa: F401  (registers `flexnet reproduce`, `flexnet report`)
