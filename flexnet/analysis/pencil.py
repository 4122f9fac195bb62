"""The zeros of a structured pencil, the core of every zero computation.

Zeros are never computed through polynomial coefficients.  For a SISO
channel (input vector Q, output row c) the zeros are the finite generalized
eigenvalues of the structured pencil

    [[A - z E,  Q],
     [cᵀ,       0]]                         (A = K, E = -M, z = u = s²: undamped)
                                             (A = state matrix, E = I, z = s: damped)

which :func:`pencil_zeros` first deflates exactly to the (n-1)×(n-1) pencil
N_Qᵀ (A - z E) N_c with orthonormal bases N_Q ⟂ Q and N_c ⟂ c: a zero is a z
for which some v ⟂ c has (A - zE) v ∥ Q.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from flexnet.errors import ModelError

__all__ = ["pencil_zeros"]
#: |β|/|α| of a pencil eigenvalue below this (scaled) means an infinite one.
INFINITE_TOLERANCE = 1e-11


# --------------------------------------------------------------------- zeros
def orthogonal_complement(B: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the space orthogonal to the columns of ``B``.

    ``B`` is n × p of full column rank (or a stack, ... × n × p; a vector of
    length n is one column); the result is n × (n - p) (or the stack), the
    trailing columns of the complete QR factor of B.
    """
    B = np.asarray(B, float)
    if B.ndim == 1:
        B = B.reshape(-1, 1)
    q, _ = np.linalg.qr(B, mode="complete")
    return q[..., B.shape[-1] :]


def _orthogonal_complement(v: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n × n-1) of the space orthogonal to vector ``v``."""
    return orthogonal_complement(np.asarray(v, float).reshape(-1, 1))


def pencil_zeros(A: np.ndarray, E: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Finite zeros z of the pencil [[A - zE, b], [cᵀ, 0]] (SISO, or square MIMO).

    Parameters
    ----------
    A, E
        n × n matrices.
    b, c
        Input column and output row (length n, nonzero); or, for p channels,
        b n × p and c p × n of full rank.

    Returns
    -------
    numpy.ndarray
        Finite zeros (complex), sorted by real then imaginary part.
    """
    if not np.any(b) or not np.any(c):
        raise ModelError("the channel is empty: the input or output does not move any independent coordinate")
    n = A.shape[0]
    Nb, Nc = orthogonal_complement(np.reshape(b, (n, -1))), orthogonal_complement(np.reshape(c, (-1, n)).T)
    Ar, Er = Nb.T @ A @ Nc, Nb.T @ E @ Nc
    if Ar.size == 0:
        return np.zeros(0, complex)
    ab = linalg.eigvals(Ar, Er, homogeneous_eigvals=True)
    alpha, beta = ab[0], ab[1]
    ratio = np.linalg.norm(Er, 2) / max(np.linalg.norm(Ar, 2), np.finfo(float).tiny)
    finite = np.abs(beta) > INFINITE_TOLERANCE * ratio * np.abs(alpha)
    z = alpha[finite] / beta[finite]
    return z[np.lexsort((z.imag, z.real))]
