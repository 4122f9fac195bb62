"""Natural frequencies [Hz] and mass-normalized mode shapes of a
:class:`~flexnet.model.linear.LinearModel`, and the modal residues of a channel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from flexnet.errors import ModelError
from flexnet.model.linear import LinearModel

__all__ = ["Modes", "modes", "residues"]


# --------------------------------------------------------------------- modes
@dataclass
class Modes:
    """Natural frequencies and mode shapes.

    Attributes
    ----------
    frequencies_hz
        Natural frequencies f = ω/2π [Hz], ascending.
    omega
        ω [rad/s].
    shapes
        Mass-normalized shapes (ΦᵀMΦ = I), columns over ``independent`` [1/√kg].
    shapes_unit
        Unit-norm shapes, largest-magnitude component positive.
    shapes_physical
        ``C @ shapes_unit``: every coordinate's motion in each unit mode [-].
    """

    frequencies_hz: np.ndarray
    omega: np.ndarray
    shapes: np.ndarray
    shapes_unit: np.ndarray
    shapes_physical: np.ndarray
    coordinates: list[str]
    independent: list[str]


def _sign_fixed(phi: np.ndarray) -> np.ndarray:
    """Flip each column so its largest-magnitude component is positive."""
    idx = np.argmax(np.abs(phi), axis=0)
    signs = np.sign(phi[idx, np.arange(phi.shape[1])])
    signs[signs == 0] = 1.0
    return phi * signs


def modes(model: LinearModel) -> Modes:
    """Modes from the symmetric-definite eigenproblem K φ = ω² M φ.

    Raises
    ------
    ModelError
        If M is not positive definite or K has a clearly negative eigenvalue
        (an unstable operating point).

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.analysis import modes
    >>> f = modes(flexnet.load("mechanisms/sr4dof.yaml").linearize()).frequencies_hz
    >>> [round(float(x), 1) for x in f]
    [18.2, 27.6, 156.4, 157.3]
    """
    try:
        w2, phi = linalg.eigh(model.K, model.M)
    except linalg.LinAlgError:
        raise ModelError("the mass matrix is not positive definite") from None
    scale = max(abs(w2).max(initial=0.0), 1.0)
    if w2.min(initial=0.0) < -1e-9 * scale:
        raise ModelError(
            f"the operating point is unstable: the stiffness matrix has a negative eigenvalue "
            f"({w2.min():.3g} rad²/s²)"
        )
    omega = np.sqrt(np.clip(w2, 0.0, None))
    phi = _sign_fixed(phi)
    unit = phi / np.linalg.norm(phi, axis=0)
    return Modes(
        frequencies_hz=omega / (2 * np.pi),
        omega=omega,
        shapes=phi,
        shapes_unit=unit,
        shapes_physical=model.C @ unit,
        coordinates=list(model.coordinates),
        independent=list(model.independent),
    )


def residues(model: LinearModel, input: str, output: str, m: Modes | None = None) -> np.ndarray:
    """Modal residues bᵢ = (c·φᵢ)(φᵢ·Q) of G(s) = Σ bᵢ/(s² + ωᵢ²) (eq. 7) [m/(N·s²)]."""
    m = m or modes(model)
    return (model.output_row(output) @ m.shapes) * (m.shapes.T @ model.input_vector(input))
