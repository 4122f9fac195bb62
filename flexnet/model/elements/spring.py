"""A linear spring between the reference points of two stages: along an
axis (translational, [N/m]) or about their rotations (torsional, [N m/rad])."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from flexnet.format.schema import GROUND, Name, Number, PoseDirection, Spec
from flexnet.model.elements.base import ENDS, POSE, Element
from flexnet.model.elements.registry import ElementType, Sampler

__all__ = ["Spring", "build_spring"]


class SpringSpec(Spec):
    """A linear spring along ``axis`` between stage ``from`` and stage ``to`` (default ground);
    ``axis: theta`` makes it torsional, between the stages' rotations."""

    type: Literal["spring"] = Field(description="Element type tag.")
    name: Name | None = Field(default=None, description="Element name (default: generated, `k1`, `k2`, ...).")
    from_: Name = Field(alias="from", description="Stage the spring acts on.")
    to: Name = Field(default=GROUND, description="Other end of the spring.")
    axis: PoseDirection = Field(description="Direction along which the spring acts, or `theta`.")
    stiffness: Number = Field(description="Stiffness [N/m], or [N m/rad] with `axis: theta`.")


@dataclass(frozen=True)
class Spring(Element):
    """V = ½ k (a·(pose_b - pose_a))² with a = (axis, 0) for a translational
    spring along unit ``axis`` or a = (0, 0, 1) for a torsional one
    (``axis=None``)."""

    axis: np.ndarray | None = field(default_factory=lambda: np.array([1.0, 0.0]))
    stiffness: float = 0.0

    #: Springs stand for actuators, bearings and the like, not manufactured flexures:
    #: tolerance studies leave them at their nominal stiffness.
    supports: ClassVar[frozenset[str]] = frozenset({"drawing", "fe", "symbolic", "points"})
    kind: ClassVar[str] = "spring"

    def summary(self) -> dict:
        if self.axis is None:
            return {"axis": "theta", "stiffness_n_m_per_rad": float(self.stiffness)}
        return {"axis": [float(v) for v in self.axis], "stiffness_n_per_m": float(self.stiffness)}

    noun: ClassVar[str] = "springs"

    @property
    def torsional(self) -> bool:
        return self.axis is None

    @property
    def capabilities(self) -> frozenset[str]:
        """A torsional spring has no closed form (the closed form covers translations)."""
        return self.supports - {"symbolic"} if self.torsional else self.supports

    @property
    def pose_axis(self) -> np.ndarray:
        """a over (x, y, θ)."""
        return np.array([0.0, 0.0, 1.0]) if self.axis is None else np.array([*self.axis, 0.0])

    def symbolic_stiffness(self, exact, stiffness, length, axial_force):
        """k a aᵀ over r = u_b - u_a [N/m] (translational springs; ``exact``: float → sympy)."""
        import sympy as sp

        if self.axis is None:
            raise NotImplementedError(
                "a torsional spring acts on rotations, which the closed form does not have"
            )
        a = sp.Matrix([exact(float(v)) for v in self.axis])
        return stiffness * a * a.T

    def fe_parts(self, context) -> list:
        """A zero-length spring between the two stage nodes."""
        from flexnet.model.fe_description import FESpring

        axis = None if self.axis is None else (float(self.axis[0]), float(self.axis[1]))
        return [FESpring(self.name, self.a, self.b, axis, float(self.stiffness))]

    def drawing(self, geometry) -> list:
        """The spring as drawn (``"drawing"`` in :attr:`supports`): along its
        axis, or torsional (axis None), between its two stages."""
        from flexnet.model.shapes import SpringShape

        axis = None if self.axis is None else np.asarray(self.axis, float)
        return [SpringShape(self.name, (self.a, self.b), axis)]

    @classmethod
    def bank(cls, elements: list[Spring]):
        axes = np.array([e.pose_axis for e in elements]).reshape(-1, POSE)
        a = np.concatenate([-axes, axes], axis=1)  # ∂s/∂P
        return a, np.array([e.stiffness for e in elements], float)

    @classmethod
    def energy_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        a, k = bank
        s = np.einsum("ek,ek->e", a, P)
        return 0.5 * k * s * s

    @classmethod
    def energy_gradient_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        a, k = bank
        return (k * np.einsum("ek,ek->e", a, P))[:, None] * a

    @classmethod
    def energy_hessian_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        a, k = bank
        return k[:, None, None] * np.einsum("ei,ej->eij", a, a)


def build_spring(spec, name: str, path: str, ctx) -> list[Element]:
    """The element of a ``spring`` entry."""
    if ctx.space.pose == 6:
        ctx.problem(
            path, "springs act in the plane only; in a file in space (`space: 3d`) use `beam` elements"
        )
        return []
    a = ctx.stage(spec.from_, f"{path}.from")
    b = ctx.stage(spec.to, f"{path}.to")
    torsional = spec.axis == "theta"
    axis = None if torsional else ctx.direction(spec.axis, f"{path}.axis")
    unit = "N*m/rad" if torsional else "N/m"
    k = ctx.number(spec.stiffness, f"{path}.stiffness", unit, positive=True)
    pose_axis = np.array([0.0, 0.0, 1.0]) if torsional else np.array([*axis, 0.0])
    if all(ctx.acts_only_on_fixed(pose_axis, s) for s in (a, b)):
        ctx.problem(f"{path}.axis", f"spring `{name}` acts only along fixed coordinates; it would do nothing")
    return [Spring(name, a, b, axis=axis, stiffness=k)]


def _draw_spring(g, name: str, a: str, b: str, axis: str):
    """A spring between a and b along ``axis`` (x or y), of 0.1-1 times the base stiffness."""
    stiffness = g.number(g.stiffness0 * g.choose.real(0.1, 1.0), "N/m")
    return {"type": "spring", "name": name, "from": a, "to": b, "axis": axis, "stiffness": stiffness}, []


#: The ``spring`` entry (registered in :mod:`flexnet.model.elements`).
SPRING = ElementType(
    SpringSpec, build_spring, prefix="k", classes=(Spring,), sampler=Sampler("coupling", _draw_spring)
)

assert ENDS == 2 * POSE
