"""flexnet: dynamics of precision flexure mechanisms.

Load a mechanism file, solve its nonlinear operating point, linearize, and
analyse modes, zeros and complex non-minimum-phase (CNMP) behaviour.

>>> import flexnet
>>> mech = flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.05, dm23=0.05)
>>> model = mech.linearize()

``import flexnet`` is cheap: the numerical modules load on first use of
:func:`load`, :func:`loads`, :class:`Mechanism` or :class:`LinearModel`.
"""

from __future__ import annotations

import sys
from importlib import import_module
from typing import TYPE_CHECKING, Any

from flexnet import _compat
from flexnet.errors import ConvergenceError, FlexnetError, ModelError, Problem, SchemaError

if TYPE_CHECKING:
    from flexnet.model.linear import LinearModel
    from flexnet.model.mechanism import Mechanism, load, loads

__version__ = "0.1.0"

__all__ = [
    "load",
    "loads",
    "Mechanism",
    "LinearModel",
    "FlexnetError",
    "SchemaError",
    "ModelError",
    "ConvergenceError",
    "Problem",
    "__version__",
]

#: Public name → the module that defines it, imported on first access.
_LAZY = {
    "load": "flexnet.model.mechanism",
    "loads": "flexnet.model.mechanism",
    "Mechanism": "flexnet.model.mechanism",
    "LinearModel": "flexnet.model.linear",
}

_compat.install()  # the old module paths (flexnet.linear, flexnet.sweep, ...) still import, with a warning


def _notebook_display() -> None:
    """Inside IPython (Jupyter), show results as HTML tables (:mod:`flexnet.viz.notebook`)."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    if shell is not None:
        from flexnet.viz import notebook

        notebook.register(shell)


_notebook_display()


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flexnet' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
