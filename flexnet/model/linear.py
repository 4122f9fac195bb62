"""The linearized mechanism about an operating point.

    M = Cᵀ diag(m) C,   K = Cᵀ (∇²V + Σ λᵢ ∇²gᵢ) C,   Q = Cᵀ f,   c = eᵀ C

in the independent coordinates z (docs/theory.md, section 5); C is the velocity map of
:mod:`flexnet.model.elimination`.  The Σλ∇²g term (load stiffening) can be turned
off to reproduce the paper's linearize-at-the-onset model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexnet.errors import ModelError
from flexnet.model.quantities import Units

__all__ = ["LinearModel"]


@dataclass
class LinearModel:
    """Linear dynamics M z̈ + D ż + K z = Σ Q_i u_i, y_j = c_j z.

    Attributes
    ----------
    M, K
        Mass [kg] and stiffness [N/m] matrices over ``independent`` (entries
        with a rotation ``STAGE.theta``: kg m, kg m², N, N m/rad; ``units``).
    C
        Velocity map (``coordinates`` × ``independent``) [-].
    coordinates, independent
        Names of all coordinates and of the independent ones.
    inputs
        Input name → generalized force vector Q per newton (per N m for a moment) [-].
    outputs
        Output name → row c over the independent coordinates [-] (y in m, or rad
        for a rotation).
    damping
        ``{"model": "modal"|"rayleigh", "ratio": ζ, "alpha": α, "beta": β}``.
    band_hz
        Upper edge of the band the model describes [Hz]: half the lowest
        natural frequency of any element's own material (the bending modes of
        beams with mass, which the lumped model lacks; see
        :attr:`flexnet.model.elements.Element.own_mode_hz`).  None when every element
        is massless: their static condensation is then exact.
    units
        Which inputs are moments and which outputs rotations: the unit of every
        coordinate, channel, residue and matrix entry
        (:class:`flexnet.model.quantities.Units`).
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    coordinates: list[str]
    independent: list[str]
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    damping: dict = field(
        default_factory=lambda: {"model": "modal", "ratio": 1e-3, "alpha": 0.0, "beta": 0.0}
    )
    operating_point: object | None = None
    name: str = "mechanism"
    band_hz: float | None = None
    units: Units = field(default_factory=Units)

    @property
    def dof(self) -> int:
        return self.M.shape[0]

    def input_vector(self, name: str) -> np.ndarray:
        """Q of input ``name``; ModelError names the declared inputs."""
        if name not in self.inputs:
            raise ModelError(f"no input `{name}` (declared inputs: {', '.join(self.inputs) or 'none'})")
        return self.inputs[name]

    def output_row(self, name: str) -> np.ndarray:
        """c of output ``name``."""
        if name not in self.outputs:
            raise ModelError(f"no output `{name}` (declared outputs: {', '.join(self.outputs) or 'none'})")
        return self.outputs[name]

    def damping_matrix(self, ratio: float | None = None) -> np.ndarray:
        """Viscous damping D [N·s/m].

        Modal: D = M Φ diag(2 ζ ωᵢ) Φᵀ M with mass-normalized Φ, so every
        mode has ratio ζ.  Rayleigh: D = α M + β K.
        """
        spec = self.damping
        if spec.get("model", "modal") == "rayleigh" and ratio is None:
            return spec.get("alpha", 0.0) * self.M + spec.get("beta", 0.0) * self.K
        from scipy.linalg import eigh

        zeta = spec.get("ratio", 1e-3) if ratio is None else ratio
        w2, phi = eigh(self.K, self.M)
        omega = np.sqrt(np.clip(w2, 0.0, None))
        MP = self.M @ phi
        return MP @ np.diag(2 * zeta * omega) @ MP.T

    def velocity_scale(self) -> float:
        """ω_s [rad/s]: the highest natural frequency, which scales the velocity states."""
        from scipy.linalg import eigh

        return float(np.sqrt(max(eigh(self.K, self.M, eigvals_only=True).max(initial=0.0), 1e-300)))

    def state_matrices(self, inputs=None, outputs=None, ratio: float | None = None, physical: bool = False):
        """(A, B, C, D) of the damped model.

        The state is x = [z, ż/ω_s] (both in m) with ω_s = :meth:`velocity_scale`:

            A = [[0, ω_s I], [-M⁻¹K/ω_s, -M⁻¹D]],  B = [0; M⁻¹Q/ω_s],  C = [c, 0],

        which keeps both blocks of A of the size of ω_s, so that zero and
        eigenvalue solvers (SLICOT's among them) stay accurate when masses
        and stiffnesses span decades.  ``physical=True`` gives x = [z, ż]
        (m and m/s) instead (same transfer functions).
        """
        inputs, outputs = self._names(inputs, self.inputs), self._names(outputs, self.outputs)
        n = self.dof
        w = 1.0 if physical else self.velocity_scale()
        Minv = np.linalg.inv(self.M)
        A = np.block(
            [[np.zeros((n, n)), w * np.eye(n)], [-Minv @ self.K / w, -Minv @ self.damping_matrix(ratio)]]
        )
        Q = np.column_stack([self.input_vector(i) for i in inputs]) if inputs else np.zeros((n, 0))
        c = np.vstack([self.output_row(o) for o in outputs]) if outputs else np.zeros((0, n))
        B = np.vstack([np.zeros((n, Q.shape[1])), Minv @ Q / w])
        Cm = np.hstack([c, np.zeros((c.shape[0], n))])
        return A, B, Cm, np.zeros((Cm.shape[0], B.shape[1]))

    @staticmethod
    def _names(names, declared) -> list[str]:
        if names is None:
            return list(declared)
        return [names] if isinstance(names, str) else list(names)

    def to_statespace(self, inputs=None, outputs=None, ratio: float | None = None, physical: bool = False):
        """scipy.signal.StateSpace of the damped model (input N, output m; states as in
        :meth:`state_matrices`)."""
        from scipy.signal import StateSpace

        return StateSpace(*self.state_matrices(inputs, outputs, ratio, physical))

    def to_control(self, inputs=None, outputs=None, ratio: float | None = None, physical: bool = False):
        """python-control StateSpace (needs the ``control`` extra), with named signals and
        states (``1.x``, and ``1.x.dot/ws`` or ``1.x.dot`` for the velocities)."""
        try:
            import control
        except ImportError:
            raise ImportError("python-control is not installed: pip install 'flexnet[control]'") from None
        inputs, outputs = self._names(inputs, self.inputs), self._names(outputs, self.outputs)
        A, B, C, D = self.state_matrices(inputs, outputs, ratio, physical)
        suffix = ".dot" if physical else ".dot/ws"
        states = [f"{c}" for c in self.independent] + [f"{c}{suffix}" for c in self.independent]
        return control.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=states, name=self.name)
