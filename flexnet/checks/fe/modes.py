"""Natural frequencies and transfer-function zeros of the beam finite-element
model (:mod:`flexnet.checks.fe`) at its operating point.

Frequencies come from the symmetric-definite eigenproblem of a
:class:`flexnet.checks.fe.FELinear`: condensed (massless beams) K φ = ω² M φ over
the stage coordinates, or, with beam mass, the full pencil (K_t, M) over
every free DOF solved as M φ = (1/ω²) K_t φ, because the element-level modes
(ω² up to ~10¹⁶ s⁻²) would otherwise swamp the low ones with roundoff
(:func:`lowest_modes`).

The zeros of a channel are the finite eigenvalues u = s² of the structured
pencil [[K_t + u M, Q], [c, 0]] (:func:`flexnet.analysis.pencil_zeros`,
never polynomial coefficients; Q the input's unit force on its stage node,
c the output's reading of its stage node), condensed or full as the
linearization is; the condensation is exact for the zeros too, since the
condensed DOFs have neither mass nor input nor output (:func:`fe_zeros`).

Units: frequencies in Hz where labelled, ω² in 1/s², zeros u = s² in
rad²/s² and s/2π in Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from flexnet import analysis
from flexnet.checks.fe import spatial
from flexnet.checks.fe.linear import FELinear, coordinate_masses, linearize
from flexnet.checks.fe.model import FEModel, FEUnsupportedError, opensees, quiet
from flexnet.errors import ModelError

__all__ = ["FEZeros", "lowest_modes", "fe_frequencies", "fe_zeros", "both_roots_hz", "INTERNAL_ZERO_LIMIT"]

#: FE zeros beyond the band are listed up to this factor times the band edge
#: [-]; further out they are those of single elements and of the artificial
#: axial stiffness, and are only counted.
INTERNAL_ZERO_LIMIT = 100.0
#: A zero u within this relative distance of an FE pole -ω² cancels it (the
#: mode is uncontrollable or unobservable); exact cancellations of a
#: mirror-symmetric mesh come out at ~1e-10.
_CANCELLED = 1e-8


def _not_positive(parts, detail: str) -> ModelError:
    return ModelError(
        f"the FE tangent stiffness is not positive definite at the operating point ({detail})",
        file=parts.file,
    )


def lowest_modes(
    lin: FELinear, count: int | None = None, up_to_hz: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """ω² [1/s²] and M-normalized shapes (all DOFs of the pencil) of the lowest modes.

    Parameters
    ----------
    lin
        A linearization (:func:`flexnet.checks.fe.linearize`).
    count
        At least this many modes (default: the number of stage coordinates).
    up_to_hz
        Also every mode below this frequency [Hz].

    Notes
    -----
    Condensed: K φ = ω² M φ directly.  Full: M φ = μ K φ, μ = 1/ω², keeping
    the largest μ — Cholesky of the well-conditioned-in-this-sense K, so the
    low modes keep their relative accuracy next to element-level modes of
    ω² ~ 10¹⁶ s⁻² (solving with M's Cholesky loses ~10⁻⁴ on them).
    """
    n = lin.K.shape[0]
    count = min(count or len(lin.coordinates), n)
    if lin.condensed:
        w2, shapes = scipy.linalg.eigh(lin.K, lin.M)
        if not np.all(w2 > 0):
            raise _not_positive(lin.parts, f"eigenvalues {w2} 1/s²")
        if up_to_hz is not None:
            count = max(count, int(np.count_nonzero(w2 < (2 * np.pi * up_to_hz) ** 2)))
        return w2[:count], shapes[:, :count]
    try:
        mu, shapes = scipy.linalg.eigh(lin.M, lin.K, subset_by_index=[n - count, n - 1])
        if up_to_hz is not None and 1.0 / mu[0] < (2 * np.pi * up_to_hz) ** 2:
            bound = 1.0 / (2 * np.pi * up_to_hz) ** 2
            mu, shapes = scipy.linalg.eigh(lin.M, lin.K, subset_by_value=[bound, np.inf])
    except np.linalg.LinAlgError as exc:
        raise _not_positive(lin.parts, "its Cholesky factorization fails") from exc
    if not np.all(mu > 0):
        raise ModelError("fewer FE modes with mass than requested", file=lin.parts.file)
    mu, shapes = mu[::-1], shapes[:, ::-1]
    shapes = shapes / np.sqrt(np.einsum("ik,ij,jk->k", shapes, lin.M, shapes))
    return 1.0 / mu, shapes


def fe_frequencies(
    fe: FEModel, method: str | None = None, count: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Tangent natural frequencies of the current FE state.

    Parameters
    ----------
    fe
        The model, at its operating point.
    method
        ``"condensed"``: :func:`flexnet.checks.fe.tangent_stiffness` with the stage
        masses (massless beams only).  ``"full"``: the full pencil (K_t, M)
        over every DOF.  ``"opensees"``: OpenSees's ``eigen -fullGenLapack``
        on the full model (dense; a check).  Default: condensed for massless
        beams, full otherwise.  OpenSees's default ARPACK solver fails on
        massless beams: the mass matrix then has rank ``n_coordinates``.  In
        space ``"opensees"`` is refused (FEUnsupportedError) where OpenSees's
        own mass differs from flexnet's: a stage inertia that is not
        diagonal in global axes, or a beam with torsional rotary inertia but
        no mass per length.
    count
        Number of modes (default: the number of coordinates).

    Returns
    -------
    frequencies : ndarray, shape (count,)
        Ascending natural frequencies [Hz].
    shapes : ndarray, shape (n_coordinates, count)
        Mode shapes over the coordinates: the rows of the mass-normalized
        FE modes (ΦᵀMΦ = I over every DOF of the pencil used).
    """
    count = count or len(fe.parts.coordinates)
    if method == "opensees":
        return _opensees_frequencies(fe, count)
    if method not in (None, "condensed", "full"):
        raise ValueError(f"method must be 'condensed', 'full' or 'opensees', got {method!r}")
    lin = linearize(fe, None if method is None else method == "full")
    w2, shapes = lowest_modes(lin, count)
    return np.sqrt(w2) / (2 * np.pi), shapes[lin.index]


def _check_opensees_mass(fe: FEModel) -> None:
    """FEUnsupportedError where OpenSees's node and element masses are not flexnet's (space)."""
    if fe.parts.space != 3:
        return
    stages = [s.name for s in fe.parts.stages if not spatial.has_diagonal_inertia(s)]
    beams = [b.name for b in fe.parts.beams if (b.polar_mass_per_length or 0) > 0 and b.mass_per_length <= 0]
    if stages or beams:
        raise FEUnsupportedError(
            "OpenSees's eigen-solver cannot have the mass of "
            + ", ".join(
                [f"stage `{n}` (products of inertia)" for n in stages] + [f"beam `{n}`" for n in beams]
            )
            + "; use the condensed or full method",
            file=fe.parts.file,
        )


def _opensees_frequencies(fe: FEModel, count: int) -> tuple[np.ndarray, np.ndarray]:
    _check_opensees_mass(fe)
    ops = opensees()
    with quiet():
        eigenvalues = np.asarray(ops.eigen("-fullGenLapack", count), dtype=float)
    if not np.all(eigenvalues > 0):
        raise _not_positive(fe.parts, f"eigenvalues {eigenvalues} 1/s²")
    dofs = fe.coordinate_dofs()
    shapes = np.array([[ops.nodeEigenvector(n, k + 1, dof) for k in range(count)] for n, dof in dofs])
    if not fe.parts.has_beam_mass:
        masses = coordinate_masses(fe.parts)
        shapes = shapes / np.sqrt(np.einsum("ik,i,ik->k", shapes, masses, shapes))
    order = np.argsort(eigenvalues)
    return np.sqrt(eigenvalues[order]) / (2 * np.pi), shapes[:, order]


@dataclass
class FEZeros:
    """Zeros of one FE channel, split at the edge of the band the lumped model describes.

    Zeros in s [rad/s] come as ±√u of each zero u = s²; Hz arrays hold s/2π.

    Attributes
    ----------
    input, output
        Channel names.
    u
        Every finite zero in u = s² [rad²/s²], ascending |u|.
    band_edge_hz
        Zeros with |s|/2π below it are "in the band" [Hz].
    zeros_hz, classes, labels
        The in-band zeros s/2π [Hz], their class counts (a CNMP quartet
        gives ``CNMP: 2``, see :func:`flexnet.analysis.classify_u`) and one
        label per in-band u.
    internal_zeros_hz, internal_classes
        The zeros beyond the band, up to ``limit_hz`` (beam-internal), and
        their class counts.
    beyond_limit
        How many zeros u lie beyond ``limit_hz`` (counted, not listed).
    cancelled_hz
        Zeros s/2π [Hz] that coincide with an FE pole: pole-zero
        cancellations of a mode the input does not excite or the output does
        not see; left out of the lists and counts above, as the lumped model
        leaves the mode out.
    condensed
        Whether the pencil was condensed onto the stage coordinates.
    """

    input: str
    output: str
    u: np.ndarray
    band_edge_hz: float
    zeros_hz: np.ndarray
    classes: dict[str, int]
    labels: list[str]
    internal_zeros_hz: np.ndarray
    internal_classes: dict[str, int]
    limit_hz: float
    beyond_limit: int
    cancelled_hz: np.ndarray
    condensed: bool

    @property
    def cnmp(self) -> int:
        """Number of CNMP zeros in the band."""
        return self.classes["CNMP"]


def both_roots_hz(u: np.ndarray) -> np.ndarray:
    """Both roots ±√u of each zero u, as s/2π [Hz], sorted by real then imaginary part."""
    root = np.sqrt(u.astype(complex))
    s = np.concatenate([root, -root]) / (2 * np.pi)
    return s[np.lexsort((s.imag, s.real))]


def _scaled_pencil_zeros(K: np.ndarray, M: np.ndarray, q: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Zeros u [rad²/s²] of [[K + u M, q], [c, 0]], the pencil scaled by D = diag(K)^-1/2 first.

    The symmetric scaling K → DKD, M → DMD, q → Dq, c → cD leaves the zeros
    unchanged in exact arithmetic.  The FE pencil needs it: it mixes
    translations [m] with rotations [rad] and stiff axial DOFs
    (EA/L = 10⁶ × 12EI/L³) with bending ones, and unscaled, the QZ roundoff
    of a CNMP quartet's real part reached 2.5·10⁻³ Hz at 1 Hz (measured
    between OpenBLAS's Haswell and SkylakeX kernels on the SR4DOF with beam
    mass); scaled, the kernels agree to 10⁻⁷ Hz (docs/validation-fe.md).
    """
    diagonal = np.diag(K)
    d = np.where(diagonal > 0, 1.0 / np.sqrt(np.where(diagonal > 0, diagonal, 1.0)), 1.0)
    return analysis.pencil_zeros(d[:, None] * K * d, -(d[:, None] * M * d), d * q, np.asarray(c) * d)


def fe_zeros(
    lin: FELinear, input: str, output: str, band_edge_hz: float, limit: float = INTERNAL_ZERO_LIMIT
) -> FEZeros:
    """Zeros of the FE channel ``input`` → ``output`` of a linearization.

    The finite eigenvalues u = s² of [[K + u M, Q], [c, 0]]
    (:func:`flexnet.analysis.pencil_zeros`, on the diagonally scaled pencil
    of :func:`_scaled_pencil_zeros`), condensed or full as
    ``lin`` is, split at ``band_edge_hz`` and classified with
    :func:`flexnet.analysis.classify_u` (scale: the band edge's ω²).  A zero
    within 10⁻⁸ (relative) of an FE pole -ω² — any mode up to the band edge,
    and at least the lowest ``n_coordinates`` — is a cancellation.

    Parameters
    ----------
    lin
        From :func:`flexnet.checks.fe.linearize`.
    input, output
        Channel names in ``lin.parts``.
    band_edge_hz
        Edge of the band the lumped model describes [Hz] (> 0).
    limit
        Zeros beyond the band are listed up to ``limit`` × the edge and only
        counted further out.
    """
    if not band_edge_hz > 0:
        raise ModelError(f"the band edge must be positive, got {band_edge_hz:g} Hz", file=lin.parts.file)
    u = _scaled_pencil_zeros(lin.K, lin.M, lin.input_vector(input), lin.output_row(output))
    u = u[np.argsort(np.abs(u))]
    poles = -lowest_modes(lin, up_to_hz=band_edge_hz)[0]
    cancelled = np.array([np.abs(poles - z).min() <= _CANCELLED * abs(z) for z in u], bool).reshape(u.shape)
    size = np.sqrt(np.abs(u)) / (2 * np.pi)
    band = (size < band_edge_hz) & ~cancelled
    internal = (size >= band_edge_hz) & (size < limit * band_edge_hz) & ~cancelled
    scale = (2 * np.pi * band_edge_hz) ** 2
    classes, labels = analysis.classify_u(u[band], scale)
    internal_classes, _ = analysis.classify_u(u[internal], scale)
    return FEZeros(
        input=input,
        output=output,
        u=u,
        band_edge_hz=float(band_edge_hz),
        zeros_hz=both_roots_hz(u[band]),
        classes=classes,
        labels=labels,
        internal_zeros_hz=both_roots_hz(u[internal]),
        internal_classes=internal_classes,
        limit_hz=float(limit * band_edge_hz),
        beyond_limit=int(np.count_nonzero((size >= limit * band_edge_hz) & ~cancelled)),
        cancelled_hz=both_roots_hz(u[cancelled]),
        condensed=lin.condensed,
    )
