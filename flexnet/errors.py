"""Error types of flexnet.

Every problem a user can cause (a bad file, an impossible model, a bad flag)
is raised as a :class:`FlexnetError`; the command line turns it into one
message and exit status 2.  Anything else escaping the library is a bug.

An optional dependency (a package extra) is imported through :func:`require`,
which turns its absence into such an error naming the extra to install.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

__all__ = [
    "FlexnetError",
    "Problem",
    "SchemaError",
    "ModelError",
    "ConvergenceError",
    "BeyondModelError",
    "MissingExtra",
    "require",
    "EXTRAS",
]


@dataclass(frozen=True)
class Problem:
    """One problem found in a mechanism file.

    Parameters
    ----------
    path
        Dotted path of the field, e.g. ``stages.2.mass`` (empty for the file).
    message
        What is wrong and what was expected.
    line
        1-based line number in the YAML file, where it is known.
    """

    path: str
    message: str
    line: int | None = None

    def describe(self, file: str | None = None) -> str:
        """Render as ``file:line: field `path`: message``."""
        where = file or "<mechanism>"
        if self.line is not None:
            where += f":{self.line}"
        field = f" field `{self.path}`:" if self.path else ""
        return f"{where}:{field} {self.message}"


class FlexnetError(Exception):
    """Base class of every user-facing error (exit status 2 on the CLI).

    ``file`` names the mechanism file and ``path`` the field of it the error is
    about (``operating_point``), where there is one.
    """

    def __init__(self, message: str, *, file: str | None = None, path: str = ""):
        super().__init__(message)
        self.file = file
        self.path = path

    def describe(self) -> str:
        """One-paragraph message for a person: ``file: field `path`: message``."""
        prefix = f"{self.file}: " if self.file else ""
        field = f"field `{self.path}`: " if self.path else ""
        return prefix + field + str(self)

    def problem(self) -> Problem:
        """The error as one :class:`Problem` (for ``flexnet check``'s list)."""
        return Problem(self.path, str(self))


class SchemaError(FlexnetError):
    """The mechanism file does not describe a valid mechanism.

    Carries every :class:`Problem` found, so ``flexnet check`` can list them
    all; ``str(error)`` describes the first one.
    """

    def __init__(self, problems: list[Problem], *, file: str | None = None):
        self.problems = list(problems)
        super().__init__(self.problems[0].message if problems else "invalid", file=file)

    def describe(self) -> str:
        first = self.problems[0].describe(self.file)
        more = len(self.problems) - 1
        if more:
            first += f" (and {more} more problem{'s' if more > 1 else ''}; run `flexnet check` to list all)"
        return first

    def describe_all(self) -> list[str]:
        """Every problem, one line each."""
        return [p.describe(self.file) for p in self.problems]


class ModelError(FlexnetError):
    """The file is valid but the mechanism it describes cannot be analysed
    (no DOF, redundant or conflicting constraints, unknown channel, ...)."""


class ConvergenceError(ModelError):
    """The nonlinear operating point could not be found."""


class BeyondModelError(ConvergenceError):
    """An equilibrium was found, but it deflects an element beyond the range its
    model is valid in (``valid_deflection``)."""


#: Module → the extra of ``pyproject.toml`` that installs it.
EXTRAS = {
    "xarray": "netcdf",
    "h5netcdf": "netcdf",
    "dask": "dask",
    "distributed": "dask",
    "control": "control",
    "slycot": "control",
    "sympy": "symbolic",
    "openseespy": "fe",
}


class MissingExtra(FlexnetError):
    """An optional dependency is not installed (exit status 2 on the CLI)."""


def require(module: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtra`.

    Parameters
    ----------
    module
        Dotted module name, e.g. ``"dask.distributed"``.
    purpose
        What needs it, for the message: ``"saving a sweep as .nc"``.

    Examples
    --------
    >>> require("json", "reading JSON").__name__
    'json'
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        top = module.partition(".")[0]
        extra = EXTRAS.get(top)
        if extra is None:
            raise MissingExtra(f"{purpose} needs {top}, which is not installed: pip install {top}") from None
        raise MissingExtra(
            f"{purpose} needs the `{extra}` extra ({top} is not installed): pip install 'flexnet[{extra}]'"
        ) from None
