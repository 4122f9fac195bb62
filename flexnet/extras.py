"""Optional dependencies (the package extras): import one, or end with a
user error naming the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from flexnet.errors import FlexnetError

__all__ = ["EXTRAS", "MissingExtra", "require"]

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
