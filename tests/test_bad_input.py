"""Bad input gets one clear answer (issue 7).

Every case goes through the command line: exit status 2, nothing on
stdout, and one line on stderr, ``flexnet: error: FILE[:LINE]: field
`PATH`: what is wrong``, naming the file, the field (where there is one), the
YAML line (where YAML gives one) and the reason.  The expected line numbers
are looked up in the mutated text, not written down.
"""

from __future__ import annotations

import json
import re
import warnings

import pytest

import flexnet

from .conftest import SR4DOF

BASE = SR4DOF.read_text()


def _line(text: str, needle: str, occurrence: int = 1) -> int:
    """1-based line of the ``occurrence``-th line containing ``needle``."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    assert len(hits) >= occurrence, f"{needle!r} not in the text"
    return hits[occurrence - 1]


def _replace(old: str, new: str, count: int = 1) -> str:
    assert old in BASE, old
    return BASE.replace(old, new, count)


def _assert_one_clear_error(code, out, err, path, field=None, line=None, says=()):
    assert code == 2, err
    assert out == "", "nothing may be written on stdout"
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    message = lines[0]
    assert message.startswith("flexnet: error: "), message
    assert str(path) in message
    if line is not None:
        assert f"{path}:{line}:" in message, message
    if field is not None:
        assert f"field `{field}`" in message, message
    for phrase in says:
        assert re.search(phrase, message), (phrase, message)
    return message


# --- the file as text: (text, field path, needle locating the line or None, phrases)
SPRING_LINE = '- {type: spring, name: k4, from: "4", axis: x, stiffness: 4.4 kN/m}'
FIRST_ELEMENT = '- {type: parallelogram, name: "12", from: "1", to: "2", direction: -x, length: L, stiffness: k, beam_mass: "2*rho*H*T*L"}'
PRESCRIBED = '- {coordinate: 1.y, value: "Y1o*L"}'


def _in_first_element(old: str, new: str) -> str:
    return _replace(FIRST_ELEMENT, FIRST_ELEMENT.replace(old, new))


def _prescribed_value(expression: str) -> str:
    return _replace(PRESCRIBED, PRESCRIBED.replace('"Y1o*L"', expression))


TEXT_CASES = {
    "malformed YAML": (
        _replace('  "3": {mass: m_secondary,', '  "3": {mass: [m_secondary,'),
        None,
        '"3": {mass: [m_secondary',
        [r"malformed YAML"],
    ),
    "tab indentation": (_replace('  "1": {mass', '\t"1": {mass'), None, '\t"1"', [r"malformed YAML", r"\\t"]),
    "unknown top-level key": (BASE + "colour: red\n", "colour", "colour: red", [r"unknown key"]),
    "unknown element key": (
        _in_first_element("stiffness: k,", "stiffness: k, colour: red,"),
        "elements.0.colour",
        "colour: red",
        [r"unknown key"],
    ),
    "unknown element type": (
        _in_first_element("type: parallelogram", "type: hinge"),
        "elements.0",
        "type: hinge",
        [r"unknown element type 'hinge'"],
    ),
    "stage referenced but not declared": (
        _in_first_element('to: "2"', 'to: "9"'),
        "elements.0.to",
        'to: "9"',
        [r"stage `9` is not declared"],
    ),
    "input on an undeclared stage": (
        _replace('P: {stage: "4"', 'P: {stage: "7"'),
        "inputs.P.stage",
        'P: {stage: "7"',
        [r"stage `7` is not declared"],
    ),
    "prescribed coordinate of an undeclared stage": (
        _replace(PRESCRIBED, PRESCRIBED.replace("1.y", "9.y")),
        "operating_point.prescribed.0.coordinate",
        "9.y",
        [r"stage `9` is not declared"],
    ),
    "duplicate stage (repeated YAML key)": (
        _replace('  "3": {mass: m_secondary', '  "2": {mass: 0.02}\n  "3": {mass: m_secondary'),
        "stages.2",
        '"2": {mass: 0.02}',
        [r"duplicate key `2`", r"first given on line \d+"],
    ),
    "duplicate stage written once quoted, once bare": (
        _replace('  "3": {mass: m_secondary', '  2: {mass: 0.02}\n  "3": {mass: m_secondary'),
        "stages.2",
        "2: {mass: 0.02}",
        [r"duplicate key `2`"],
    ),
    "duplicate key inside an element": (
        _replace(SPRING_LINE, SPRING_LINE.replace("name: k4,", "name: k4, name: k6,")),
        "elements.4.name",
        "name: k6",
        [r"duplicate key `name`"],
    ),
    "duplicate parameter": (
        _replace("  nu: 0.33", "  nu: 0.33\n  nu: 0.3"),
        "parameters.nu",
        "nu: 0.3 ",
        [r"duplicate key `nu`"],
    ),
    "duplicate element name": (
        _replace('name: "24"', 'name: "12"'),
        "elements.1.name",
        'name: "12", from: "2"',
        [r"duplicate element name `12`"],
    ),
    "direction vector zero": (
        _in_first_element("direction: -x", "direction: [0, 0]"),
        "elements.0.direction",
        "direction: [0, 0]",
        [r"zero"],
    ),
    "direction naming no axis": (
        _in_first_element("direction: -x", "direction: +w"),
        "elements.0.direction",
        "direction: +w",
        [r"expected \+x, -x, \+y, -y"],
    ),
    "direction in space in a planar file": (
        _in_first_element("direction: -x", "direction: +z"),
        "elements.0.direction",
        "direction: +z",
        [r"`\+z` is a direction in space; this file is planar \(add `space: 3d`\)"],
    ),
    "input along a coordinate a bearing fixes": (
        _replace('P: {stage: "4", direction: +x}', 'P: {stage: "4", direction: +y}'),
        "inputs.P.direction",
        'P: {stage: "4"',
        [r"4\.y", r"bearing", r"do nothing"],
    ),
    "output along a coordinate a bearing fixes": (
        _replace('X1: {stage: "1", direction: +x}', 'X1: {stage: "4", direction: -y}'),
        "outputs.X1.direction",
        'X1: {stage: "4"',
        [r"read zero"],
    ),
    "spring along fixed coordinates only": (
        _replace(SPRING_LINE, SPRING_LINE.replace("axis: x", "axis: y")),
        "elements.4.axis",
        "name: k4",
        [r"spring `k4`", r"fixed"],
    ),
    "expression with an unknown name": (
        _prescribed_value('"Y1x*L"'),
        "operating_point.prescribed.0.value",
        "Y1x",
        [r"unknown name `Y1x`"],
    ),
    "expression with a syntax error": (
        _prescribed_value('"Y1o*"'),
        "operating_point.prescribed.0.value",
        "Y1o*",
        [r"cannot parse"],
    ),
    "expression calling __import__": (
        _prescribed_value("\"__import__('os').system('true')\""),
        "operating_point.prescribed.0.value",
        "__import__",
        [r"not allowed|may be called"],
    ),
    "expression with attribute access": (
        _prescribed_value('"L.real"'),
        "operating_point.prescribed.0.value",
        "L.real",
        [r"not allowed"],
    ),
    "expression with a lambda": (
        _prescribed_value('"(lambda: 1)()"'),
        "operating_point.prescribed.0.value",
        "lambda",
        [r"not allowed|may be called"],
    ),
    "expression too large to be physical": (
        _prescribed_value('"10**400"'),
        "operating_point.prescribed.0.value",
        "10**400",
        [r"too large to be physical"],
    ),
    "integer literal too large to be physical": (
        _prescribed_value('"1' + "0" * 400 + '"'),
        "operating_point.prescribed.0.value",
        "1000000000",
        [r"too large to be physical|longer than"],
    ),
    "quantity of the wrong dimension": (
        _replace("mass: 0.284", 'mass: "284 mm"'),
        "stages.1.mass",
        '"284 mm"',
        [r"`284 mm` is a length \(m\) but the field expects a mass \(kg\)"],
    ),
    "parameter declared in the wrong unit": (
        _replace("  L: 47.5 mm ", "  L: 50 kg "),
        "parameters.L",
        "L: 50 kg",
        [r"parameter `L` is a mass \(kg\), declared as `50 kg`, but its uses make it a length \(m\)"],
    ),
    "mass given an expression in metres": (
        _replace('"3": {mass: m_secondary,', '"3": {mass: "L*2",'),
        "stages.3.mass",
        '"3": {mass: "L*2"',
        [
            r"`L\*2` is a length \(m\) but the field expects a mass \(kg\)",
            r"`L` is a length \(m\), declared as `47.5 mm` on line 9",
        ],
    ),
    "dimensionless parameter given a length": (
        _replace("  nu: 0.33 ", "  nu: 0.33 mm "),
        "parameters.nu",
        "nu: 0.33 mm",
        [
            r"parameter `nu` is a length \(m\), declared as `0.33 mm`, but its uses make it a dimensionless number"
        ],
    ),
    "sum of a mass and a length": (
        _replace('"3": {mass: m_secondary,', '"3": {mass: "m_secondary + L",'),
        "stages.3.mass",
        "m_secondary + L",
        [r"adds or subtracts different dimensions: `m_secondary` is a mass \(kg\) but `L` is a length \(m\)"],
    ),
    "length to the power of a parameter": (
        _prescribed_value('"L**Y1o"'),
        "operating_point.prescribed.0.value",
        "L**Y1o",
        [r"`L`, the base of `L\*\*Y1o`, must be dimensionless but is a length \(m\)"],
    ),
    "square root of a length as a length": (
        _prescribed_value('"sqrt(L)"'),
        "operating_point.prescribed.0.value",
        "sqrt(L)",
        [r"`sqrt\(L\)` is a quantity in m\^\(1/2\) but the field expects a length \(m\)"],
    ),
    "spring stiffness in newtons": (
        _replace(SPRING_LINE, SPRING_LINE.replace("4.4 kN/m", "4.4 kN")),
        "elements.4.stiffness",
        "stiffness: 4.4 kN}",
        [r"`4.4 kN` is a force \(N\) but the field expects a force per length \(N/m\)"],
    ),
    "circular parameters": (
        _replace("  nu: 0.33 ", '  nu: "nu*1" '),
        "parameters.nu",
        '  nu: "nu*1"',
        [r"circular definition"],
    ),
    "Poisson's ratio out of range": (
        _in_first_element("stiffness: k,", "beam: {thickness: T, height: H, E: E, nu: 0.7},"),
        "elements.0.beam.nu",
        "nu: 0.7",
        [r"Poisson's ratio must lie in"],
    ),
    "a stage that no element connects": (
        _replace('  "5": {mass', '  "6": {mass: 0.1}\n  "5": {mass'),
        "stages.6",
        '"6": {mass: 0.1}',
        [r"not connected"],
    ),
    "held_by naming nothing": (
        _replace(PRESCRIBED, PRESCRIBED.replace('"Y1o*L"}', '"Y1o*L", held_by: Q}')),
        "operating_point.prescribed.0.held_by",
        "held_by: Q",
        [r"neither an input \(declared: P\) nor a coordinate"],
    ),
    "a list where a number is expected": (
        _replace("mass: 0.284", "mass: [0.284]"),
        "stages.1.mass",
        "mass: [0.284]",
        [r"expected a number"],
    ),
    "a required field missing": (
        _in_first_element("length: L, ", ""),
        "elements.0.length",
        FIRST_ELEMENT.replace("length: L, ", ""),
        [r"required field is missing"],
    ),
    "NUL character": (_replace("name: sr4dof", "name: sr\x00dof"), None, "sr\x00dof", [r"U\+0000"]),
    "two YAML documents": (BASE + "---\nname: other\n", None, None, [r"malformed YAML", r"single document"]),
    "not a mapping at the top": ("- 1\n- 2\n", None, None, [r"expected a mapping"]),
    "only a comment": ("# nothing here\n", None, None, [r"expected a mapping", r"nothing"]),
    "YAML anchor and alias": (
        _replace('  "1": {mass: 0.284', '  "1": {mass: &m 0.284').replace(
            '"4": {mass: 0.177', '"4": {mass: *m'
        ),
        None,
        "&m",
        [r"anchors and aliases"],
    ),
    "explicit YAML tag": (
        _replace("mass: 0.284", 'mass: !!float ""'),
        None,
        "!!float",
        [r"the YAML tag `!!float` is not supported"],
    ),
    "a date where a number is expected": (
        _replace("mass: 0.284", "mass: 2024-01-05 10:00:00"),
        "stages.1.mass",
        "2024-01-05 10:00:00",
        [r"cannot parse|expected a number"],
    ),
    "nesting too deep": ("a: " + "[" * 5000 + "]" * 5000 + "\n", None, "a:", [r"nested deeper than"]),
}


BAD_NUMBERS = {
    "zero": "0",
    "negative": "-1.5",
    "NaN": ".nan",
    "infinite": ".inf",
    "minus infinite": "-.inf",
}
NUMBER_FIELDS = {
    "mass": ("mass: 0.284", "mass: VALUE", "stages.1.mass"),
    "length": ("length: L, stiffness: k,", "length: VALUE, stiffness: k,", "elements.0.length"),
    "stiffness": ("stiffness: 4.4 kN/m", "stiffness: VALUE", "elements.4.stiffness"),
}
for _field, (_old, _new, _path) in NUMBER_FIELDS.items():
    for _kind, _value in BAD_NUMBERS.items():
        _phrase = r"not finite" if "nan" in _value or "inf" in _value else r"must be positive"
        _text = _new.replace("VALUE", _value)
        TEXT_CASES[f"{_kind} {_field}"] = (_replace(_old, _text), _path, _text, [_phrase])


@pytest.mark.parametrize("case", sorted(TEXT_CASES))
def test_bad_file_gives_one_clear_error(case, tmp_path, run_cli):
    text, field, needle, says = TEXT_CASES[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    line = _line(text, needle) if needle else None
    code, out, err = run_cli("info", path)
    _assert_one_clear_error(code, out, err, path, field=field, line=line, says=says)


def test_check_lists_every_problem_while_info_gives_the_first(tmp_path, run_cli):
    text = _replace("mass: 0.284", "mass: -1").replace('to: "2"', 'to: "9"', 1)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    code, out, err = run_cli("check", path)
    assert code == 2 and out == ""
    listed = err.strip().splitlines()
    assert len(listed) == 3 and listed[-1] == f"flexnet: 2 problems in {path}"
    assert f"{path}:{_line(text, 'mass: -1')}: field `stages.1.mass`" in listed[0]
    target_line = _line(text, 'to: "9"')
    assert f"{path}:{target_line}: field `elements.0.to`" in listed[1]
    message = _assert_one_clear_error(*run_cli("info", path), path, field="stages.1.mass")
    assert "and 1 more problem; run `flexnet check`" in message


def test_check_goes_past_unknown_keys_to_the_value_problems(tmp_path, run_cli):
    text = _replace("mass: 0.284", "mass: -1, colour: red").replace('to: "2"', 'to: "9"', 1)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    code, out, err = run_cli("check", path)
    assert code == 2 and out == ""
    listed = err.strip().splitlines()
    assert listed[-1] == f"flexnet: 3 problems in {path}"
    line = _line(text, "colour: red")
    assert f"{path}:{line}: field `stages.1.colour`: unknown key" in listed[0]
    assert f"{path}:{line}: field `stages.1.mass`: must be positive" in listed[1]
    target_line = _line(text, 'to: "9"')
    assert f"{path}:{target_line}: field `elements.0.to`" in listed[2]


@pytest.mark.parametrize(
    "setting, field, says",
    [
        ("Y1o=0.97", "operating_point", "would deflect 48% of its length"),  # beyond the model
        ("Y1o=3", "operating_point", "would deflect 150% of its length"),  # meant 3 %
    ],
)
def test_check_lists_a_mechanism_it_cannot_analyse_like_any_other_problem(run_cli, setting, field, says):
    # one output format: the list of problems and its count, never `flexnet: error:`
    code, out, err = run_cli("check", SR4DOF, "--set", setting)
    listed = err.strip().splitlines()
    assert code == 2 and out == "" and "flexnet: error" not in err
    assert listed[-1] == f"flexnet: 1 problem in {SR4DOF}"
    assert f"field `{field}`:" in listed[0] and says in listed[0]
    code, out, _ = run_cli("check", SR4DOF, "--set", setting, "--json")
    (problem,) = json.loads(out)["problems"]
    assert code == 2 and problem["path"] == field and says in problem["message"]


def test_check_lists_redundant_constraints_like_any_other_problem(tmp_path, run_cli):
    path = tmp_path / "redundant.yaml"
    path.write_text(
        "stages:\n  s: {mass: 0.1}\nelements:\n"
        "  - {type: parallelogram, from: ground, to: s, direction: +x, length: 0.05, stiffness: 1000}\n"
        "  - {type: parallelogram, from: ground, to: s, direction: +x, length: 0.05, stiffness: 1000}\n"
    )
    code, out, err = run_cli("check", path)
    assert code == 2 and "flexnet: error" not in err and "redundant" in err
    assert err.strip().splitlines()[-1] == f"flexnet: 1 problem in {path}"


def test_a_negative_parameter_is_reported_where_it_is_used(tmp_path, run_cli):
    path = tmp_path / "bad.yaml"
    path.write_text(_replace('  k: "24*E/(1-nu**2)*I/L**3"', '  k: "-24*E/(1-nu**2)*I/L**3"'))
    code, out, err = run_cli("info", path)
    message = _assert_one_clear_error(
        code, out, err, path, field="elements.0.stiffness", says=[r"must be positive"]
    )
    assert "and 3 more problems" in message  # the four flexures using k, listed by `flexnet check`


def test_a_bad_parameter_is_reported_once(tmp_path, run_cli):
    path = tmp_path / "bad.yaml"
    path.write_text(_replace("  L: 47.5 mm", '  L: "47.5 * mmm"'))
    code, out, err = run_cli("check", path)
    assert code == 2
    problems = [line for line in err.splitlines() if "field `" in line]
    # L is used by seven other fields; only L itself is reported
    assert (
        len(problems) == 1 and "field `parameters.L`" in problems[0] and "unknown name `mmm`" in problems[0]
    )


# --- mechanisms that are valid files but cannot be analysed
def _write(tmp_path, text):
    path = tmp_path / "model.yaml"
    path.write_text(text)
    return path


NO_DOF = """\
stages:
  s: {mass: 0.1, fixed: [x]}
elements:
  - {type: parallelogram, name: p, from: ground, to: s, direction: +y, length: 0.05, stiffness: 1000}
"""

CONFLICTING = """\
stages:
  s: {mass: 0.1}
elements:
  - {type: parallelogram, name: right, from: ground, to: s, direction: +x, length: 0.05, stiffness: 1000}
  - {type: parallelogram, name: left, from: ground, to: s, direction: -x, length: 0.05, stiffness: 1000}
"""


def test_mechanism_without_dof(tmp_path, run_cli):
    path = _write(tmp_path, NO_DOF)
    _assert_one_clear_error(*run_cli("info", path), path, says=[r"no degree of freedom"])


def test_stage_held_by_two_opposed_parallelograms(tmp_path, run_cli):
    path = _write(tmp_path, CONFLICTING)
    message = _assert_one_clear_error(*run_cli("info", path), path, says=[r"redundant or conflicting"])
    # each flexure involved is named with the entry and line that define it
    assert "right (elements.0, line 4)" in message and "left (elements.1, line 5)" in message


def test_unreachable_operating_point(tmp_path, run_cli):
    # 1 -> 2 runs along -x, so the arc-length law gives x2 - x1 = 0.6 t²/L >= 0:
    # holding 1.x at 0 and 2.x below it cannot be reached.
    text = _replace(
        PRESCRIBED,
        PRESCRIBED + '\n    - {coordinate: 1.x, value: 0}\n    - {coordinate: 2.x, value: "-0.01*L"}',
    )
    path = _write(tmp_path, text)
    _assert_one_clear_error(
        *run_cli("matrices", path), path, field="operating_point", says=[r"no static equilibrium"]
    )
    # check lists it as its one problem, in its own format
    code, out, err = run_cli("check", path)
    first, count = err.strip().splitlines()
    assert code == 2 and "field `operating_point`: no static equilibrium" in first
    assert count == f"flexnet: 1 problem in {path}"


def test_operating_point_beyond_what_a_beam_can_reach(run_cli):
    # Y1o = 3 (meant 3 %) asks every flexure for a deflection of 1.5 L
    message = _assert_one_clear_error(
        *run_cli("matrices", SR4DOF, "--set", "Y1o=3"), SR4DOF, field="operating_point", says=[r"150%"]
    )
    assert "fractions" in message


def test_beams_beyond_double_precision_are_refused(run_cli):
    # L = 1e29 m (meant 1e29 of something else): below the 1e30 of any number, but
    # the beams' stiffness at rest no longer exists in double precision; one clear
    # error, no traceback (a spatial beam's singular interior: test_space_stacked)
    path = SR4DOF.parent / "xy_stage_beams.yaml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        run = run_cli("modes", path, "--set", "L=1e29m")
    _assert_one_clear_error(*run, path, says=[r"beam `a\.ps\.1`", "double precision"])


def test_deflection_beyond_ten_percent_is_warned_not_refused(run_cli):
    # Y1o = 25 %: every flexure deflects Y1o/2 = 12.5 % of L (docs/theory.md, section 2), above the 10 % of the 3/5 law
    code, out, err = run_cli("matrices", SR4DOF, "--set", "Y1o=0.25")
    assert code == 0
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 4 and all("12.5% of its length" in w and "10%" in w for w in warnings)
    code, out, err = run_cli("check", SR4DOF, "--set", "Y1o=0.25")
    assert code == 0 and err.count("12.5%") == 4
    code, out, err = run_cli("matrices", SR4DOF, "--set", "Y1o=0.09")
    assert code == 0 and "warning" not in err


# --- the command line
def test_set_of_an_undeclared_parameter(run_cli):
    message = _assert_one_clear_error(
        *run_cli("info", SR4DOF, "--set", "Y10=0.05"),
        SR4DOF,
        field="parameters.Y10",
        says=[r"no such parameter"],
    )
    assert "Y1o" in message  # the declared names are listed


SWEEP = ["sweep", SR4DOF, "--input", "P", "--output", "X1"]
BAD_UNITS = {
    "--set Y1o in mm": (
        ["info", SR4DOF, "--set", "Y1o=0.05mm"],
        "parameters.Y1o",
        r"`Y1o` is a length \(m\), set to `0.05mm`, but its uses make it a dimensionless number "
        r"\(inferred from `operating_point.prescribed.0.value`, line \d+\)",
    ),
    "--set L in kg": (
        ["info", SR4DOF, "--set", "L=50kg"],
        "parameters.L",
        r"`L` is a mass \(kg\), set to `50kg`, but its uses make it a length \(m\)",
    ),
    "--grid L in kg": (
        [*SWEEP, "--grid", "L=45kg:50kg:3"],
        "parameters.L",
        r"`L` is a mass \(kg\), given by `--grid L=45kg:50kg:3`, but its uses make it a length \(m\)",
    ),
    "--path dm23 in g": (
        ["veering", SR4DOF, "--path", "dm23=0g:1g:5"],
        "parameters.dm23",
        r"`dm23` is a mass \(kg\), given by `--path dm23=0g:1g:5`, .* a dimensionless number",
    ),
    "--grid with one bound bare": (
        [*SWEEP, "--grid", "L=45mm:50:3"],
        None,
        r"--grid: give both values with units or neither \(a bare value is SI\)",
    ),
    "--grid in an unknown unit": ([*SWEEP, "--grid", "L=45qq:50qq:3"], None, r"--grid: unknown unit `qq`"),
    "--random of two dimensions": (
        [*SWEEP, "--random", "L=normal(47.5mm,1kg)"],
        None,
        r"`47.5mm` is a length \(m\) but `1kg` is a mass \(kg\)",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_UNITS))
def test_values_in_the_wrong_units_on_the_command_line(case, run_cli):
    argv, field, says = BAD_UNITS[case]
    _assert_one_clear_error(*run_cli(*argv), SR4DOF, field=field, says=[says])


def test_set_without_a_value(run_cli):
    _assert_one_clear_error(
        *run_cli("info", SR4DOF, "--set", "Y1o"), "flexnet", says=[r"--set expects NAME=VALUE"]
    )


@pytest.mark.parametrize("flag, name", [("--input", "Q"), ("--output", "X9")])
def test_channel_naming_nothing(flag, name, run_cli):
    args = {"--input": "P", "--output": "X1", flag: name}
    message = _assert_one_clear_error(
        *run_cli("zeros", SR4DOF, "--input", args["--input"], "--output", args["--output"]),
        SR4DOF,
        says=[rf"no {flag[2:]} `{name}`"],
    )
    assert "declared" in message


def test_channel_naming_nothing_through_the_api():
    model = flexnet.load(SR4DOF).linearize()
    with pytest.raises(flexnet.ModelError, match=r"declared inputs: P"):
        model.input_vector("Q")
    with pytest.raises(flexnet.ModelError, match=r"declared outputs: X1"):
        model.output_row("Y1")


# --- the file as bytes
def test_file_not_utf8(tmp_path, run_cli):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(BASE.replace("aluminium", "aluminium \u00e0 chaud").encode("latin-1"))
    _assert_one_clear_error(*run_cli("info", path), path, says=[r"not UTF-8", r"byte \d+"])


def test_empty_file(tmp_path, run_cli):
    path = tmp_path / "empty.yaml"
    path.write_bytes(b"")
    _assert_one_clear_error(*run_cli("info", path), path, says=[r"empty"])
    path.write_text("\n  \n")
    _assert_one_clear_error(*run_cli("info", path), path, says=[r"empty"])


def test_file_over_10_mb(tmp_path, run_cli):
    from flexnet.format.source import MAX_FILE_BYTES

    path = tmp_path / "huge.yaml"
    path.write_bytes(BASE.encode() + b"#" * (MAX_FILE_BYTES + 1 - len(BASE.encode())))
    _assert_one_clear_error(*run_cli("info", path), path, says=[r"10 MB"])


def test_text_over_10_mb_through_the_api():
    from flexnet.format.source import MAX_FILE_BYTES

    with pytest.raises(flexnet.SchemaError, match="10 MB"):
        flexnet.loads(BASE + "#" * MAX_FILE_BYTES)


def test_missing_file_and_directory(tmp_path, run_cli):
    _assert_one_clear_error(
        *run_cli("info", tmp_path / "nope.yaml"), tmp_path / "nope.yaml", says=[r"cannot read"]
    )
    _assert_one_clear_error(*run_cli("info", tmp_path), tmp_path, says=[r"cannot read"])


def _billion_laughs(levels: int = 10, width: int = 10) -> str:
    lines = ['l0: &l0 "lol"']
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_rejected_at_its_first_anchor(tmp_path, run_cli):
    # Fully expanded this would hold 10^9 strings; it is refused while composing
    # line 1 (the first anchor), before anything is expanded.
    path = tmp_path / "bomb.yaml"
    path.write_text(_billion_laughs())
    _assert_one_clear_error(*run_cli("info", path), path, line=1, says=[r"anchors and aliases"])


def test_alias_bomb_inside_a_valid_file(tmp_path, run_cli):
    path = tmp_path / "bomb.yaml"
    path.write_text(BASE + "bomb:\n" + "".join(f"  {line}\n" for line in _billion_laughs().splitlines()))
    _assert_one_clear_error(
        *run_cli("info", path), path, line=_line(path.read_text(), "&l0"), says=[r"anchors and aliases"]
    )


@pytest.mark.parametrize(
    "fixed, free",
    [("[y]", "x"), ("[x]", "y"), ("[theta]", "x or y")],
)
def test_a_bearing_that_leaves_a_direction_free_is_no_path_to_ground(tmp_path, run_cli, fixed, free):
    # stages joined only to each other, one of them on a bearing that holds one
    # coordinate: the pair still translates (or turns) freely, a 0 Hz mode
    path = tmp_path / "partial.yaml"
    path.write_text(
        f"stages:\n  s: {{mass: 0.1, inertia: 1.0e-6, position: [0, 0], fixed: {fixed}}}\n  t: {{mass: 0.1}}\n"
        "elements:\n  - {type: spring, from: s, to: t, axis: +x, stiffness: 100}\n"
        "  - {type: spring, from: s, to: t, axis: +y, stiffness: 100}\n"
    )
    code, out, err = run_cli("check", path)
    assert code == 2 and f"no bearing holds {free}" in err and "field `stages.s`" in err


def test_bearings_holding_both_directions_ground_a_group(tmp_path, run_cli):
    path = tmp_path / "held.yaml"
    path.write_text(
        "stages:\n  s: {mass: 0.1, fixed: [x]}\n  t: {mass: 0.1, fixed: [y]}\n"
        "elements:\n  - {type: spring, from: s, to: t, axis: +x, stiffness: 100}\n"
        "  - {type: spring, from: s, to: t, axis: +y, stiffness: 100}\n"
    )
    code, out, err = run_cli("check", path)
    assert code == 0, err
