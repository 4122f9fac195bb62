"""One descriptor per element type: a new type is its class and its registry
entry, and every part of flexnet that knows element types learns it from there.

The toy type here, a ``bushing`` (an isotropic planar spring, energy
½ k |u_b - u_a|² between two stages' reference points), exists only inside
these tests: registered, it goes through the loader, ``check``, ``info``,
``modes``, ``zeros``, ``draw``, the JSON Schema, the error messages and the
random mechanisms without any other module changing.
"""

from __future__ import annotations

import ast
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
import pytest
from pydantic import Field

import flexnet
from flexnet.format.schema import GROUND, Name, Number, Spec
from flexnet.model.elements import Element, registry
from flexnet.model.elements.base import ENDS
from flexnet.model.shapes import SpringShape

ROOT = Path(__file__).resolve().parents[1]


class BushingSpec(Spec):
    """An isotropic spring between the reference points of ``from`` and ``to``."""

    type: Literal["bushing"] = Field(description="Element type tag.")
    name: Name | None = None
    from_: Name = Field(alias="from")
    to: Name = GROUND
    stiffness: Number = Field(description="Stiffness in every planar direction [N/m].")


@dataclass(frozen=True)
class Bushing(Element):
    stiffness: float = 0.0

    supports: ClassVar[frozenset[str]] = frozenset({"drawing"})
    kind: ClassVar[str] = "bushing"

    def summary(self) -> dict:
        return {"stiffness_n_per_m": float(self.stiffness)}

    def drawing(self, geometry) -> list:
        # two springs, along x and along y: the neutral primitives the drawing renders
        return [SpringShape(self.name, self.stages, np.array(axis)) for axis in ((1.0, 0.0), (0.0, 1.0))]

    @classmethod
    def bank(cls, elements):
        selector = np.zeros((2, ENDS))
        selector[0, 0], selector[0, 3], selector[1, 1], selector[1, 4] = -1, 1, -1, 1
        return selector, np.array([e.stiffness for e in elements])

    @classmethod
    def energy_batch(cls, bank, P):
        S, k = bank
        r = P @ S.T
        return 0.5 * k * np.einsum("ei,ei->e", r, r)

    @classmethod
    def energy_gradient_batch(cls, bank, P):
        S, k = bank
        return k[:, None] * (P @ S.T @ S)

    @classmethod
    def energy_hessian_batch(cls, bank, P):
        S, k = bank
        return k[:, None, None] * (S.T @ S)[None]


def build_bushing(spec, name, path, ctx):
    a = ctx.stage(spec.from_, f"{path}.from")
    b = ctx.stage(spec.to, f"{path}.to")
    return [
        Bushing(name, a, b, stiffness=ctx.number(spec.stiffness, f"{path}.stiffness", "N/m", positive=True))
    ]


def draw_bushing(g, name, a, b, axis):
    return {"type": "bushing", "name": name, "from": a, "to": b, "stiffness": g.stiffness0}, []


BUSHING = registry.ElementType(
    BushingSpec,
    build_bushing,
    prefix="bu",
    classes=(Bushing,),
    sampler=registry.Sampler("coupling", draw_bushing),
)

#: Stage a on an ideal parallelogram from ground along +x (8000 N/m across it, in
#: y) and a bushing of 2000 N/m to ground; stage b on a through a bushing of
#: 500 N/m.
FILE = """\
name: bushed
stages:
  a: {mass: 0.5, position: [0, 0]}
  b: {mass: 0.1, position: [0.03, 0]}
elements:
  - {type: parallelogram, from: ground, to: a, direction: +x, length: 0.05, stiffness: 8000}
  - {type: bushing, from: a, to: ground, stiffness: 2000}
  - {type: bushing, from: b, to: a, stiffness: 500}
inputs:
  F: {stage: a, direction: +y}
outputs:
  Y: {stage: a, direction: +y}
"""


@pytest.fixture
def bushing(tmp_path):
    path = tmp_path / "bushed.yaml"
    path.write_text(FILE)
    with registry.registered(BUSHING):
        yield path


def test_the_registry_knows_the_shipped_types_in_order():
    assert [t.tag for t in registry.types()] == ["parallelogram", "dpfm", "spring", "beam"]
    assert registry.element_type("beam").supports >= {"drawing", "fe", "tolerance"}
    assert "symbolic" not in registry.element_type("beam").supports


def test_a_toy_type_loads_and_gets_its_prefix(bushing):
    text = FILE.replace("{type: bushing, from: b,", "{type: bushing, name: null, from: b,")
    mech = flexnet.loads(text)
    assert [e.name for e in mech.elements] == ["p1", "bu2", "bu3"]
    # DOF: a.y (a.x is tied to ground at rest), b.x, b.y
    assert mech.dof == 3 and sorted(mech.independent) == ["a.y", "b.x", "b.y"]


def test_a_toy_type_is_unknown_once_unregistered(tmp_path):
    path = tmp_path / "bushed.yaml"
    path.write_text(FILE)
    with pytest.raises(flexnet.SchemaError, match="unknown element type 'bushing'"):
        flexnet.load(path)


def test_the_modes_of_a_toy_type_are_its_physics(bushing):
    # y: [[k_p + k1 + k2, -k2], [-k2, k2]] with masses 0.5 and 0.1; b.x alone: k2/m_b
    from flexnet.analysis import modes

    f = modes(flexnet.load(bushing).linearize()).frequencies_hz
    K = np.array([[8000.0 + 2000.0 + 500.0, -500.0], [-500.0, 500.0]])
    M = np.diag([0.5, 0.1])
    expected = np.sort(np.r_[np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real), np.sqrt(5000.0)])
    np.testing.assert_allclose(f, expected / (2 * np.pi), rtol=1e-12)


def test_a_toy_type_goes_through_the_commands(bushing, run_cli, tmp_path):
    code, out, err = run_cli("check", str(bushing))
    assert code == 0, err
    code, out, _ = run_cli("info", str(bushing))
    assert code == 0 and "bu2" in out and "bushing" in out and "k 2000 N/m" in out
    code, out, _ = run_cli("info", str(bushing), "--json")
    rows = {r["name"]: r for r in json.loads(out)["elements"]}
    assert rows["bu3"]["stiffness_n_per_m"] == 500 and rows["bu3"]["type"] == "bushing"
    code, out, _ = run_cli("modes", str(bushing), "--json")
    assert code == 0 and len(json.loads(out)["frequencies_hz"]) == 3
    code, out, err = run_cli("zeros", str(bushing), "--input", "F", "--output", "Y", "--json")
    # F on a.y to a.y: one zero pair at s² = -k2/m_b (b alone on its bushing), 11.25 Hz
    assert code == 0, err
    zeros = json.loads(out)["zeros_hz"]
    assert np.abs(zeros[0]["im"]) == pytest.approx(np.sqrt(500 / 0.1) / (2 * np.pi), rel=1e-9)
    picture = tmp_path / "bushed.png"
    code, out, err = run_cli("draw", str(bushing), "--out", str(picture))
    assert code == 0 and picture.stat().st_size > 10_000 and "cannot draw" not in err


def test_the_schema_and_its_messages_list_a_toy_type(bushing, tmp_path):
    from flexnet.model.mechanism import file_schema

    refs = [ref["$ref"] for ref in file_schema()["properties"]["elements"]["items"]["oneOf"]]
    assert refs[-1] == "#/$defs/BushingSpec"
    path = tmp_path / "untyped.yaml"
    path.write_text(FILE.replace("{type: bushing, from: b,", "{from: b,"))
    with pytest.raises(flexnet.SchemaError, match=r"\(parallelogram, dpfm, spring, beam or bushing\)"):
        flexnet.load(path)


def test_random_mechanisms_draw_a_toy_coupling_type(bushing):
    from flexnet.checks.random_mechanisms import coupling_kinds, random_mechanism

    assert coupling_kinds() == ("spring", "bushing")
    drawn = [random_mechanism(seed, couplings=("bushing",)) for seed in range(20)]
    entries = [e for g in drawn for e in g.data["elements"] if e["type"] == "bushing"]
    assert entries, "no bushing in 20 random mechanisms"
    for g in drawn:
        assert g.load().dof == g.expected_dof


def test_no_module_outside_the_elements_names_an_element_type():
    # the type tags appear as text only inside flexnet/model/elements (the random
    # mechanisms, messages and schema all take them from the registry)
    tags = {t.tag for t in registry.types()}
    offenders = []
    for path in (ROOT / "flexnet").rglob("*.py"):
        if "elements" in path.parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Compare) and any(
                isinstance(c, ast.Constant) and c.value in tags for c in node.comparators
            ):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
            if isinstance(node, ast.Dict) and any(
                isinstance(k, ast.Constant) and k.value == "type" for k in node.keys
            ):
                values = [
                    v
                    for k, v in zip(node.keys, node.values)
                    if isinstance(k, ast.Constant) and k.value == "type"
                ]
                if any(isinstance(v, ast.Constant) and v.value in tags for v in values):
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, offenders
