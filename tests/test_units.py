"""Dimensions on every number (issue 13): the rules of flexnet.format.dimensions, the
unit cache of flexnet.format.units, and units on --set, --grid and --random.

The dimensions these tests expect are those of SI (a stiffness is N/m =
kg/s², a pressure Pa = kg/(m s²), an angle is dimensionless); exponents are
exact, so they are compared with ``==``.  Unit conversions are compared
with pint's own ``to_base_units`` exactly: the cache stores pint's factor
and the value is the same product, so a shipped file's numbers (and its
M, K) do not change by a single bit.
"""

from __future__ import annotations

import json
import os
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import yaml

import flexnet
from flexnet.checks.random_mechanisms import random_mechanism
from flexnet.errors import SchemaError
from flexnet.format import dimensions, units
from flexnet.format.expressions import ExpressionError, evaluate, match_quantity, names_in, quantity
from flexnet.format.library import names, starter_names, starter_text
from flexnet.format.units import DIMENSIONLESS, Dimension, unit_si
from flexnet.model.mechanism import check

from .conftest import MECHANISMS, SR4DOF
from .test_startup import loaded_modules

# exponents of (m, kg, s, A, K, mol, cd), written out: nothing converts units before the cache fixture
LENGTH, MASS, TIME = (Dimension(tuple(int(i == k) for i in range(7))) for k in range(3))
FORCE = MASS * LENGTH / TIME**2
STIFFNESS = FORCE / LENGTH
BASE = SR4DOF.read_text()


def _dimensions(mech) -> dict:
    return mech.data.parameter_dimensions


# ------------------------------------------------------------ dimensions
def test_dimensions_are_exact_exponent_vectors_with_readable_names():
    assert Dimension.of("kN/m") == STIFFNESS == MASS / TIME**2
    assert STIFFNESS.describe() == "a force per length (N/m)"
    assert Dimension.of("Pa").si == "kg/(m*s^2)"
    assert Dimension.of("N*m/rad") == Dimension.of("J")  # radians are dimensionless
    assert Dimension.of("deg") == DIMENSIONLESS and DIMENSIONLESS.describe() == "a dimensionless number"
    root = LENGTH ** Fraction(1, 2)
    assert root.exponents[0] == Fraction(1, 2) and root.si == "m^(1/2)" and root**2 == LENGTH
    assert (MASS * LENGTH**3).describe() == "a quantity in kg*m^3"


def _shipped_quantities() -> set[str]:
    """Every quantity written in a shipped mechanism or starter file."""
    texts = [p.read_text() for p in MECHANISMS.glob("*.yaml")] + [starter_text(k) for k in starter_names()]
    found: set[str] = set()

    def visit(node):
        if isinstance(node, dict):
            for value in node.values():
                visit(value)
        elif isinstance(node, list):
            for value in node:
                visit(value)
        elif isinstance(node, str) and match_quantity(node):
            try:
                if quantity(node) is not None:
                    found.add(node)
            except ExpressionError:  # a coordinate such as `1.y`, not a number
                pass

    for text in texts:
        visit(yaml.safe_load(text))
    return found


def test_quantities_convert_exactly_as_pint_does():
    import pint

    registry = pint.UnitRegistry()
    shipped = _shipped_quantities()
    assert {"47.5 mm", "69 GPa", "0.509 mm^4", "4.4 kN/m"} <= shipped
    rng = np.random.default_rng(3)
    generated = {f"{float(v)!r} {u}" for u in ("mm", "g", "kN/m") for v in rng.uniform(0.01, 1e4, 50)}
    for text in shipped | generated:
        number, unit = match_quantity(text).groups()
        reference = registry.Quantity(float(number), registry.parse_units(unit.strip())).to_base_units()
        value, dimension = quantity(text)
        assert value == reference.magnitude, text  # the same product: exact
        assert dimension == Dimension.of(str(reference.units).replace(" ", "").replace("**", "^")), text


# ------------------------------------------------------------ the cache
@pytest.fixture
def cache_home(tmp_path, monkeypatch) -> Path:
    """An empty cache folder of this test's own."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    return tmp_path / "flexnet" / "units.json"


def _pint_version() -> str:
    from importlib.metadata import version

    return version("pint")


def _write_cache(path: Path, pint_version: str, units_: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"format": 1, "pint": pint_version, "units": units_}))


def test_the_tests_do_not_use_the_users_cache():
    assert units.cache_file() != Path.home() / ".cache" / "flexnet" / "units.json"
    assert os.environ["XDG_CACHE_HOME"] in str(units.cache_file())


def test_a_miss_is_converted_by_pint_and_written_atomically(cache_home):
    assert unit_si("mm") == (0.001, LENGTH)
    data = json.loads(cache_home.read_text())
    assert data["pint"] == _pint_version()
    assert data["units"]["mm"] == [0.001, ["1", "0", "0", "0", "0", "0", "0"]]
    assert [p.name for p in cache_home.parent.iterdir()] == ["units.json"]  # no temporary file left


def test_a_hit_is_read_from_the_cache_file(cache_home):
    # a factor pint would never give proves the file, not pint, answered
    _write_cache(cache_home, _pint_version(), {"mm": [0.002, ["1", "0", "0", "0", "0", "0", "0"]]})
    assert unit_si("mm") == (0.002, LENGTH)


@pytest.mark.parametrize(
    "content",
    [
        json.dumps({"format": 1, "pint": "0.0-other", "units": {"mm": [0.002, ["1"] + ["0"] * 6]}}),
        json.dumps({"format": 1, "pint": "__current__", "units": {"mm": [0.002, ["1", "0"]]}}),
        '{"format": 1, "pint": ',
        "\x00\xff not json",
    ],
    ids=["other pint version", "malformed entry", "truncated", "garbage"],
)
def test_an_unusable_cache_file_is_ignored_and_replaced(cache_home, content):
    cache_home.parent.mkdir(parents=True)
    cache_home.write_text(content.replace("__current__", _pint_version()), encoding="latin-1")
    assert unit_si("mm") == (0.001, LENGTH)
    assert json.loads(cache_home.read_text())["units"]["mm"][0] == 0.001


def test_an_unwritable_cache_folder_only_costs_time(tmp_path, monkeypatch):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # flexnet/ cannot be created under a file
    assert unit_si("kN/m") == (1000.0, STIFFNESS)
    assert blocker.read_text() == ""


def test_info_imports_pint_only_on_a_cache_miss(tmp_path):
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    code = f"from flexnet.cli import main\nmain(['info', {str(SR4DOF)!r}])"
    assert "pint" in loaded_modules(code, env)  # cold: pint converts `47.5 mm` & co.
    assert "mm" in json.loads((tmp_path / "flexnet" / "units.json").read_text())["units"]
    assert "pint" not in loaded_modules(code, env)  # warm: the cache answers


def test_unknown_and_offset_units_are_refused(cache_home):
    with pytest.raises(units.UnitError, match="unknown unit `qq`"):
        unit_si("qq")
    with pytest.raises(units.UnitError, match="offset"):
        unit_si("degC")
    with pytest.raises(ExpressionError, match=r"`47.5 kg` is a mass \(kg\), expected a length \(m\)"):
        evaluate("47.5 kg", unit="m")


# ------------------------------------------------------------ inference
SR4DOF_DIMENSIONS = {
    "L": LENGTH,
    "H": LENGTH,
    "E": FORCE / LENGTH**2,
    "nu": DIMENSIONLESS,
    "I": LENGTH**4,
    "k": STIFFNESS,
    "m_secondary": MASS,
    "Y1o": DIMENSIONLESS,  # "Y1o*L" is a length: a fraction of L
    "dm23": DIMENSIONLESS,  # "m_secondary*(1+dm23)"
}


def test_sr4dof_parameters_have_the_dimensions_of_their_values_and_uses():
    found = _dimensions(flexnet.load(SR4DOF))
    assert {k: found[k] for k in SR4DOF_DIMENSIONS} == SR4DOF_DIMENSIONS


@pytest.mark.parametrize("name", names())
def test_every_shipped_mechanism_passes(name):
    mech, problems = check(name)
    assert problems == [] and mech is not None
    assert all(d is None or isinstance(d, Dimension) for d in _dimensions(mech).values())


@pytest.mark.parametrize("kind", starter_names())
def test_every_starter_passes(kind):
    assert flexnet.loads(starter_text(kind)).dof >= 1


def test_shipped_dimensions_inferred_through_loads_inertias_and_densities():
    dpfm = _dimensions(flexnet.load("dpfm"))
    assert dpfm["Fx"] == FORCE and dpfm["Yo"] == DIMENSIONLESS and dpfm["dms"] == DIMENSIONLESS
    beams = _dimensions(flexnet.load("sr4dof_beams", rho=2700))
    assert beams["rho"] == MASS / LENGTH**3  # `density: rho`
    assert beams["J_motion"] == MASS * LENGTH**2  # a bare expression takes the inertia field's
    xy = _dimensions(flexnet.load("xy_stage"))
    assert xy["Ymso"] == DIMENSIONLESS and all(xy[f"dm{c}"] == DIMENSIONLESS for c in "abcdefgh")


def test_beam_mass_makes_rho_a_density():
    mech = flexnet.load(SR4DOF, rho=2700)  # the shipped beam_mass: "2*rho*H*T*L"
    assert _dimensions(mech)["rho"] == MASS / LENGTH**3
    with pytest.raises(SchemaError, match=r"parameter `rho` is a quantity in kg/m\^2, set to `2700 kg/m\^2`"):
        flexnet.load(SR4DOF, rho="2700 kg/m^2")


@pytest.mark.parametrize("seed", range(40))
def test_random_mechanisms_pass(seed):
    # numbers written as plain numbers, quantities and "factor*L0" / "factor*k0"
    found = _dimensions(random_mechanism(seed).load())
    assert found["L0"] in (None, LENGTH) and found["k0"] in (None, STIFFNESS)


TWO_UNKNOWNS = """\
parameters: {a: 0.05, b: 4, spare: 3, x: "2e-3*a"}
stages:
  s: {mass: "a*b"}
elements:
  - {type: parallelogram, from: ground, to: s, direction: +y, length: a, stiffness: 1000}
  - {type: spring, from: s, axis: x, stiffness: "2*500"}
"""


def test_products_of_unknowns_are_solved_and_unused_parameters_stay_unchecked():
    found = _dimensions(flexnet.loads(TWO_UNKNOWNS))
    # mass a*b with length a: b is a mass per length
    assert found["a"] == LENGTH and found["b"] == MASS / LENGTH and found["x"] == LENGTH
    assert found["spare"] is None


def test_names_in_texts_that_also_look_like_quantities():
    assert names_in("2e-3*L") == {"L"}  # not the quantity "2 e-3*L"
    text = TWO_UNKNOWNS.replace("spare: 3, x", "spare: 3, x2: x, x")  # x2 before x: dependency order
    assert flexnet.loads(text).parameters["x2"] == pytest.approx(2e-3 * 0.05, rel=1e-15)


def test_a_bare_override_keeps_the_dimension_of_the_value_it_replaces():
    mech = flexnet.load(SR4DOF, L=0.05, Y1o=0.05)
    assert mech.parameters["L"] == 0.05 and _dimensions(mech)["L"] == LENGTH
    assert _dimensions(flexnet.load(SR4DOF, L="50 mm"))["L"] == LENGTH
    assert _dimensions(flexnet.load(SR4DOF, k="24*E*I/L**3"))["k"] == STIFFNESS


@pytest.mark.parametrize(
    ("overrides", "field", "says"),
    [
        (
            {"L": "50 kg"},
            "parameters.L",
            r"`L` is a mass \(kg\), set to `50 kg`, but its uses make it a length \(m\)",
        ),
        ({"Y1o": "0.05mm"}, "parameters.Y1o", r"`Y1o` is a length \(m\), .* a dimensionless number"),
        ({"k": "24*E*I/L**2"}, "parameters.k", r"`k` is a force \(N\), set to .* a force per length \(N/m\)"),
        ({"nu": "0.33 mm"}, "parameters.nu", r"`nu` is a length \(m\), .* dimensionless"),
    ],
)
def test_overrides_that_contradict_the_file_name_the_parameter(overrides, field, says):
    with pytest.raises(SchemaError) as raised:
        flexnet.load(SR4DOF, **overrides)
    assert [p.path for p in raised.value.problems] == [field]
    assert re.search(says, raised.value.problems[0].message)


def test_moving_the_operating_point_checks_units_too():
    mech = flexnet.load(SR4DOF)
    # 1.y is prescribed, a constraint the solver meets to roundoff: 1e-12 relative
    assert mech.operating_point_at(Y1o=0.02).displacements["1.y"] == pytest.approx(0.02 * 0.0475, rel=1e-12)
    with pytest.raises(SchemaError, match=r"`Y1o` is a length \(m\), set to `1 mm`"):
        mech.operating_point_at(Y1o="1 mm")


def test_a_structural_sweep_checks_dimensions_once(monkeypatch):
    from flexnet.studies.sweep import sweep

    runs = []
    real = dimensions._Checker.run
    monkeypatch.setattr(dimensions._Checker, "run", classmethod(lambda cls, *a: runs.append(1) or real(*a)))
    dimensions.analyse.cache_clear()
    mech = flexnet.load(SR4DOF)
    assert len(runs) == 1
    runs.clear()
    result = sweep(mech, "P", "X1", grid={"L": np.linspace(0.045, 0.05, 4), "Y1o": [0.0, 0.05]})
    assert result.points == 8 and len(runs) == 1  # four mechanisms rebuilt, one analysis


# ------------------------------------------------------------ the command line
def test_grid_values_with_units_are_si_and_bare_ones_are_si_too(run_cli):
    sweep = ["sweep", SR4DOF, "--input", "P", "--output", "X1", "--json"]
    code, out, err = run_cli(*sweep, "--grid", "L=45mm:50mm:3")
    assert code == 0 and json.loads(out)["axes"]["L"] == pytest.approx([0.045, 0.0475, 0.05], rel=1e-15)
    assert "bare value" not in err
    code, out, err = run_cli(*sweep, "--grid", "L=40:50:3")  # metres, as asked
    assert code == 0 and json.loads(out)["axes"]["L"] == [40.0, 45.0, 50.0]
    assert "`L` is 40 to 50 m; the file gives `L` in mm" in err


def test_random_values_with_units(run_cli):
    code, out, err = run_cli(
        "sweep", SR4DOF, "--input", "P", "--output", "X1", "--json", "--samples", "200",
        "--random", "L=uniform(47mm,48mm)",
    )  # fmt: skip
    samples = np.array(json.loads(out)["samples"]["L"])
    assert code == 0 and samples.min() >= 0.047 and samples.max() <= 0.048


def test_set_values_with_units_and_bare(run_json, run_cli):
    lengths = {
        e["length_m"] for e in run_json("info", SR4DOF, "--set", "L=50mm")["elements"] if "length_m" in e
    }
    assert lengths == {0.05}
    code, out, err = run_cli("info", SR4DOF, "--set", "L=0.05")
    assert code == 0 and err == ""  # SI metres, near the file's 47.5 mm: no remark
    code, out, err = run_cli("info", SR4DOF, "--set", "L=47.5")
    assert code == 0 and "`L` is 47.5 m; the file gives `L` in mm (write the unit" in err


def test_help_says_what_a_bare_number_means(run_cli):
    code, out, _ = run_cli("sweep", "--help")
    text = " ".join(out.split())
    assert "bare numbers are SI in the parameter's dimension" in text and "L=45mm:50mm:3" in text
    code, out, _ = run_cli("info", "--help")
    assert "a bare number, SI in the parameter's dimension" in " ".join(out.split())
