"""Fuzzing the loader: mutated mechanism files either load or raise
:class:`flexnet.FlexnetError`, never anything else (issue 7).

The shipped files are mutated twice over: as data (keys and values deleted,
duplicated, renamed, replaced by values of other types, numbers by hostile
numbers, strings by expressions and injections) and then as text (truncated,
characters inserted, lines duplicated or dropped).  A file that loads is also
solved and linearized, which must equally end in a model or a FlexnetError.
"""

from __future__ import annotations

import copy
import math

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import flexnet

from .conftest import MECHANISMS

SHIPPED = sorted(MECHANISMS.glob("*.yaml"))
DATA = {path.name: yaml.safe_load(path.read_text()) for path in SHIPPED}

HOSTILE_NUMBERS = [0, -1, 1e-300, -1e-300, 1e300, 10**400, math.nan, math.inf, -math.inf, 1e29, 3, 0.5]
HOSTILE_TEXT = [
    "",
    " ",
    "x",
    "+z",
    "ground",
    "1.x",
    "ground.x",
    "L*",
    "L/0",
    "(-1)**0.5",
    "sqrt(-1)",
    "sqrt(1, 2)",
    "__import__('os').system('true')",
    "L.__class__",
    "(lambda: 1)()",
    "[1, 2]",
    "9" * 400,
    "2**2**2**2**2**2",
    "1e400",
    "47.5 mm",
    "47.5 kg",
    "1 furlong",
    "1 m^9999",
    "1 " + "m" * 600,
    "nan",
    "inf",
    "pi",
    "k",
    "L",
    "Y1o*L",
    "-k",
    "\x00",
    "\u00e9\u00e8",
    "{a: 1}",
    "&a",
    "*a",
]
LEAVES = st.one_of(
    st.sampled_from(HOSTILE_NUMBERS),
    st.sampled_from(HOSTILE_TEXT),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.text(max_size=20),
    st.booleans(),
    st.none(),
)
VALUES = st.recursive(
    LEAVES,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.dictionaries(st.sampled_from(["a", "mass", "type", "1", "x"]), inner, max_size=3),
    ),
    max_leaves=6,
)


def _paths(node, prefix=()):
    """Every path to a value in the tree (dict keys and list indices)."""
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _paths(value, (*prefix, i))


def _get(node, path):
    for part in path:
        node = node[part]
    return node


STAGE_KEYS = {"from", "to", "primary", "secondary", "reference", "stage"}
DIRECTION_KEYS = {"direction", "axis"}
DIRECTIONS = st.one_of(
    st.sampled_from(["+x", "-x", "+y", "-y"]),
    st.lists(st.floats(-2, 2), min_size=2, max_size=2),
)
SCALES = [0.0, -1.0, 1e-9, 1e-3, 0.5, 2.0, 1e3, 1e9]


def _physical_mutation(draw, data, path) -> None:
    """A change that keeps the file well-formed but may break the mechanism:
    rewire an element, turn a direction, scale a number, move a bearing,
    drop an element or shift the operating point."""
    parent, last = _get(data, path[:-1]), path[-1]
    stages = [*data.get("stages", {}), "ground"] if isinstance(data.get("stages"), dict) else ["ground"]
    value = parent[last]
    if last in STAGE_KEYS:
        parent[last] = draw(st.sampled_from(stages))
    elif last in DIRECTION_KEYS:
        parent[last] = draw(DIRECTIONS)
    elif last == "fixed":
        parent[last] = draw(st.lists(st.sampled_from(["x", "y"]), max_size=2))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        parent[last] = value * draw(st.sampled_from(SCALES))
    elif isinstance(value, str) and last in ("value", "force", "mass", "length", "stiffness"):
        parent[last] = f"({value})*{draw(st.sampled_from(SCALES))!r}"
    elif path[:1] == ("elements",) and len(path) == 2:
        del parent[last]


@st.composite
def mutated_data(draw):
    name = draw(st.sampled_from(sorted(DATA)))
    data = copy.deepcopy(DATA[name])
    if draw(st.booleans()):
        for _ in range(draw(st.integers(1, 4))):
            _physical_mutation(draw, data, draw(st.sampled_from([p for p in _paths(data) if p])))
        return data
    for _ in range(draw(st.integers(1, 4))):
        paths = [p for p in _paths(data) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, last = _get(data, path[:-1]), path[-1]
        operation = draw(
            st.sampled_from(["delete", "replace", "rename", "duplicate", "wrap", "stringify", "swap"])
        )
        if operation == "delete":
            del parent[last]
        elif operation == "replace":
            parent[last] = draw(VALUES)
        elif operation == "rename" and isinstance(parent, dict):
            new = draw(
                st.one_of(st.sampled_from([*parent, "ground", "from", "to", "1", "x"]), st.text(max_size=8))
            )
            parent[new] = parent.pop(last)
        elif operation == "duplicate":
            if isinstance(parent, list):
                parent.append(copy.deepcopy(parent[last]))
            else:
                parent[f"{last}_copy"] = copy.deepcopy(parent[last])
        elif operation == "wrap":
            parent[last] = [parent[last]]
        elif operation == "stringify":
            parent[last] = str(parent[last])
        elif operation == "swap":
            other = draw(st.sampled_from(paths))
            try:
                parent[last] = copy.deepcopy(_get(data, other))
            except (KeyError, IndexError, TypeError):
                pass  # the other path went away with an earlier change
    return data


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


def _dump(data) -> str:
    return yaml.dump(data, Dumper=_NoAliases, sort_keys=False, allow_unicode=True)


@st.composite
def mutated_text(draw):
    text = (
        _dump(draw(mutated_data()))
        if draw(st.booleans())
        else (MECHANISMS / draw(st.sampled_from(sorted(DATA)))).read_text()
    )
    for _ in range(draw(st.integers(0, 3))):
        position = draw(st.integers(0, len(text)))
        operation = draw(st.sampled_from(["truncate", "insert", "duplicate line", "drop line"]))
        if operation == "truncate":
            text = text[:position]
        elif operation == "insert":
            text = (
                text[:position]
                + draw(st.sampled_from([":", "- ", "{", "]", "&a ", "*a", "\t", '"', "  ", "\n", "!!float "]))
                + text[position:]
            )
        else:
            lines = text.splitlines(keepends=True)
            if lines:
                k = min(position, len(lines) - 1)
                lines[k : k + 1] = [lines[k]] * 2 if operation == "duplicate line" else []
                text = "".join(lines)
    return text


def _load_and_linearize(text: str) -> None:
    try:
        mech = flexnet.loads(text, name="fuzzed.yaml")
        mech.linearize()
    except flexnet.FlexnetError as exc:
        # the message a user would see must render
        assert exc.describe()
        if isinstance(exc, flexnet.SchemaError):
            assert exc.problems and all(p.describe() for p in exc.problems)


# 200 examples of each kind keep the run to ~20 s on two cores; deadline off
# because a mutated file may legitimately take a load-stepping solve.
FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(mutated_data())
def test_mutated_data_loads_or_raises_a_flexnet_error(data):
    _load_and_linearize(_dump(data))


@FUZZ
@given(mutated_text())
def test_mutated_text_loads_or_raises_a_flexnet_error(text):
    _load_and_linearize(text)


def test_the_mutations_reach_both_outcomes():
    """The strategies are not trivially rejecting: some mutated files still load."""
    from hypothesis import find

    find(mutated_data(), lambda d: _loads(_dump(d)), settings=settings(max_examples=200, database=None))
    find(mutated_data(), lambda d: not _loads(_dump(d)), settings=settings(max_examples=200, database=None))


def _loads(text: str) -> bool:
    try:
        flexnet.loads(text)
    except flexnet.FlexnetError:
        return False
    return True


def test_property_tests_do_not_depend_on_wall_clock_time():
    # the profile of conftest.py: no deadline for any hypothesis test or settings()
    assert settings().deadline is None
    assert settings(max_examples=5).deadline is None
