"""flexnet: dynamics of precision flexure mechanisms.

Load a mechanism file, solve its nonlinear operating point, linearize, and
analyse modes, zeros and complex non-minimum-phase (CNMP) behaviour.

>>> import flexnet
>>> mech = flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.05, dm23=0.05)
>>> model = mech.linearize()
"""

from .errors import ConvergenceError, FlexnetError, ModelError, Problem, SchemaError
from .linear import LinearModel
from .mechanism import Mechanism, load, loads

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
