"""The registry of element types: one descriptor per ``type`` of the file format.

Everything flexnet knows about an element type is in its :class:`ElementType`:
the pydantic model of its file entry (the schema's tags, messages and the
JSON Schema derive from it), the builder of its elements, the prefix of its
default names, the element classes it builds (their capabilities: drawing,
beam finite elements, the closed form, tolerance), and how the random
mechanisms of the property tests draw it.  A new flexure type is one module
under ``flexnet/model/elements/`` with its element class, its entry model and
one :func:`register` call; nothing else changes.

Examples
--------
>>> from flexnet.model.elements import registry
>>> [t.tag for t in registry.types()]
['parallelogram', 'dpfm', 'spring', 'beam']
>>> registry.element_type("dpfm").prefix
'dpfm'
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Literal, get_args

from pydantic import BaseModel

from flexnet.model.elements.base import Element

__all__ = [
    "ElementType",
    "Sampler",
    "register",
    "unregister",
    "registered",
    "types",
    "element_type",
    "spec_models",
]


@dataclass(frozen=True)
class Sampler:
    """How the random-mechanism generator (:mod:`flexnet.checks.random_mechanisms`)
    draws an entry of an element type.

    ``role`` is ``"module"`` (the entry joins stage ``a`` to stage ``b`` along an
    axis and ties their coordinates along it: a flexure that guides) or
    ``"coupling"`` (the entry only adds stiffness between two stages along an
    axis).  ``draw(choose, name, a, b, direction, fields, new_stage)`` returns
    the entry (a mapping, as in a file) and the pairs of stages it ties along
    the axis of ``direction``; ``choose`` draws numbers and options,
    ``fields()`` gives a flexure's ``length`` and ``stiffness`` entries and
    ``new_stage(masses)`` declares a new stage and returns its name.
    """

    role: Literal["module", "coupling"]
    draw: Callable[..., tuple[dict[str, Any], list[tuple[str, str]]]]


@dataclass(frozen=True)
class ElementType:
    """One element type of the mechanism file.

    Attributes
    ----------
    spec
        The pydantic model of an entry; its ``type`` field is a one-value
        ``Literal``, the tag of the type in files (:attr:`tag`).
    build
        ``build(spec, name, path, context) → list[Element]``: the elements of a
        validated entry (``path`` is its field path, for messages; ``context``
        evaluates numbers, stages and directions and collects problems).
    prefix
        Default element names are the prefix and the entry's position: ``p3``.
    classes
        The :class:`~flexnet.model.elements.base.Element` classes ``build`` makes.
    sampler
        How random mechanisms draw it (None: they do not).
    space_classes
        The classes ``build`` makes in a file in space (``space: 3d``); none: the
        type is planar only, and its builder refuses a file in space.
    """

    spec: type[BaseModel]
    build: Callable[..., list[Element]]
    prefix: str
    classes: tuple[type[Element], ...]
    sampler: Sampler | None = None
    space_classes: tuple[type[Element], ...] = ()

    @property
    def tag(self) -> str:
        """The ``type`` of the entry in a file."""
        (tag,) = get_args(self.spec.model_fields["type"].annotation)
        return tag

    @property
    def supports(self) -> frozenset[str]:
        """Capabilities every element of the type has (see :data:`~flexnet.model.elements.base.CAPABILITIES`)."""
        return frozenset.intersection(*(c.supports for c in self.classes))


_REGISTRY: dict[str, ElementType] = {}


def register(element: ElementType) -> ElementType:
    """Add ``element`` to the registry (its tag must be new); returns it."""
    if element.tag in _REGISTRY:
        raise ValueError(f"element type {element.tag!r} is already registered")
    _REGISTRY[element.tag] = element
    return element


def unregister(tag: str) -> None:
    """Remove the type ``tag`` from the registry."""
    del _REGISTRY[tag]


@contextmanager
def registered(element: ElementType) -> Iterator[ElementType]:
    """The registry with ``element`` added for the duration of a ``with`` block."""
    register(element)
    try:
        yield element
    finally:
        unregister(element.tag)


def types() -> list[ElementType]:
    """Every registered type, in the order of registration."""
    return list(_REGISTRY.values())


def element_type(tag: str) -> ElementType:
    """The registered type ``tag`` (KeyError if there is none)."""
    return _REGISTRY[tag]


def spec_models() -> dict[str, type[BaseModel]]:
    """Tag → entry model of every registered type (what the schema validates against)."""
    return {tag: t.spec for tag, t in _REGISTRY.items()}
