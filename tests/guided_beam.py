"""The exact inextensible elastica of a guided beam (both ends clamped, no
axial force), and the lumped parallelogram with the elastica's quartic
energy term, as a patch for measurements.

Shared by tests/test_fe_crosscheck.py and benchmarks/fe_tables.py (section
stiffening); the figures are recorded in docs/validation-fe.md ("The 3/5 law
in a single DPFM", "What the lumped parallelogram lacks").

By symmetry the midpoint of a guided beam is an inflection point, so each
half is a cantilever loaded at its tip.  Integrating θ'' = -cos θ (unit tip
force and EI, arc length s) from the inflection point with slope θm until
θ = 0 gives the half beam's length s*, run x* and rise y*; θm is chosen so
that y*/s* = t/L.  A guided beam of length L deflecting t under a transverse
force F then has

* the shortening (s* - x*)/s* · L, against the 3/5 law's (3/5) t²/L;
* the secant stiffness F/t = s*³/(3 y*) · 12 EI/L³ = (1 + a (t/L)² + …) 12 EI/L³,
  a → 36/35 as t → 0.

The lumped parallelogram's energy is ½ k t²; with the elastica's stiffening it
would be ½ k t² (1 + (18/35) (t/L)²), i.e. ½ k t² + (9/35) k t⁴/L², whose
tangent stiffness is k (1 + (108/35) (t/L)²).
"""

from __future__ import annotations

import contextlib

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

#: Secant stiffening of the guided-beam elastica: F/t = k (1 + STIFFENING (t/L)²) to second order.
STIFFENING = 36 / 35


def _half_beam(theta_mid: float) -> tuple[float, float, float]:
    """(s*, x*, y*) of the half beam with slope ``theta_mid`` at the inflection point."""

    def clamp(s, z):
        return z[0]

    clamp.terminal, clamp.direction = True, -1
    sol = solve_ivp(
        lambda s, z: [z[1], -np.cos(z[0]), np.cos(z[0]), np.sin(z[0])],
        [0, 10],
        [theta_mid, 0.0, 0.0, 0.0],
        events=clamp,
        rtol=1e-12,
        atol=1e-14,
    )
    s = sol.t_events[0][0]
    _, _, x, y = sol.y_events[0][0]
    return s, x, y


def _half_beam_at(t_over_L: float) -> tuple[float, float, float]:
    theta = brentq(lambda a: (lambda s, x, y: y / s)(*_half_beam(a)) - t_over_L, 1e-6, 1.0, xtol=1e-15)
    return _half_beam(theta)


def shortening_ratio(t_over_L: float) -> float:
    """The elastica's shortening over the 3/5 law's, (s* - x*) s* / ((3/5) y*²)."""
    s, x, y = _half_beam_at(t_over_L)
    return (s - x) * s / (0.6 * y * y)


def secant_stiffness_ratio(t_over_L: float) -> float:
    """F/t of the elastica over the linear 12 EI/L³: s*³ / (3 y*)."""
    s, _, y = _half_beam_at(t_over_L)
    return s**3 / (3 * y)


def _energy(cls, bank, P):
    t = cls.deflection_batch(bank, P)
    tau = t / bank.length
    return 0.5 * bank.stiffness * t * t * (1 + 0.5 * STIFFENING * tau**2)


def _energy_gradient(cls, bank, P):
    r, J, _ = cls._motion(bank, P)
    t = np.einsum("ek,ek->e", bank.n, r)
    tau = t / bank.length
    return (bank.stiffness * t * (1 + STIFFENING * tau**2))[:, None] * np.einsum("ek,ekj->ej", bank.n, J)


def _energy_hessian(cls, bank, P):
    r, J, H = cls._motion(bank, P)
    t = np.einsum("ek,ek->e", bank.n, r)
    tau = t / bank.length
    nJ = np.einsum("ek,ekj->ej", bank.n, J)
    k = bank.stiffness
    tangent = (k * (1 + 3 * STIFFENING * tau**2))[:, None, None] * np.einsum("ei,ej->eij", nJ, nJ)
    return tangent + (k * t * (1 + STIFFENING * tau**2))[:, None, None] * np.einsum("ek,ekij->eij", bank.n, H)


@contextlib.contextmanager
def quartic_parallelogram():
    """Give every ideal parallelogram the energy ½ k t² + (9/35) k t⁴/L² while
    the block runs (a measurement of a proposed change; not flexnet's model)."""
    from flexnet.model.elements.parallelogram import Parallelogram

    names = ("energy_batch", "energy_gradient_batch", "energy_hessian_batch")
    saved = {name: Parallelogram.__dict__[name] for name in names}
    for name, function in zip(names, (_energy, _energy_gradient, _energy_hessian)):
        setattr(Parallelogram, name, classmethod(function))
    try:
        yield
    finally:
        for name, method in saved.items():
            setattr(Parallelogram, name, method)
