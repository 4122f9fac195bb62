"""The mechanism files shipped with flexnet, addressable by name.

The files live in the checkout's ``mechanisms/`` folder, which the package
maps onto :mod:`flexnet.mechanisms`, so an installed wheel carries the same
files.  A path that exists always wins over a shipped name.

>>> from flexnet.format.library import names, resolve
>>> names()
['cross_pivot', 'dpfm', 'leaf_guide', 'leaf_guide_3d', 'lever_amplifier', 'sr4dof', 'sr4dof_3d', 'sr4dof_beams', 'xy_stage', 'xy_stage_3d', 'xy_stage_beams']
>>> resolve("sr4dof").name
'sr4dof.yaml'
"""

from __future__ import annotations

from importlib.resources import files
from importlib.resources.abc import Traversable
from os import PathLike
from pathlib import Path

from flexnet.errors import Problem, SchemaError

__all__ = ["names", "resolve", "starter_names", "starter_text"]

_SUFFIX = ".yaml"


def _folder(package: str) -> Traversable:
    return files(package)


def _yaml_names(folder: Traversable) -> list[str]:
    return sorted(e.name[: -len(_SUFFIX)] for e in folder.iterdir() if e.name.endswith(_SUFFIX))


def names() -> list[str]:
    """Names of the shipped mechanisms (``flexnet info NAME`` works for each)."""
    return _yaml_names(_folder("flexnet.mechanisms"))


def _is_bare_name(text: str) -> bool:
    return bool(text) and not any(c in text for c in "/\\.")


def resolve(path_or_name: str | PathLike[str] | Traversable) -> Traversable | Path:
    """The file to read for ``path_or_name``: the path itself when it exists,
    else the shipped mechanism of that name (``sr4dof``).

    Returns the path unchanged when it neither exists nor is a bare name, so
    that reading it reports the missing file.

    Raises
    ------
    flexnet.SchemaError
        For a bare name (no folder, no suffix) that is neither a file nor a
        shipped mechanism; the message lists the shipped names.
    """
    if not isinstance(path_or_name, (str, PathLike)):
        return path_or_name  # already a resource
    path = Path(path_or_name)
    text = str(path_or_name)
    if path.exists() or not _is_bare_name(text):
        return path
    if text in names():
        return _folder("flexnet.mechanisms") / f"{text}{_SUFFIX}"
    shipped = ", ".join(names())
    message = f"no such file, and no shipped mechanism of that name (shipped: {shipped})"
    raise SchemaError([Problem("", message)], file=text)


def starter_names() -> list[str]:
    """Kinds of starter file ``flexnet new`` writes."""
    return _yaml_names(_folder("flexnet") / "starters")


def starter_text(kind: str) -> str:
    """The commented starter file ``kind`` (see :func:`starter_names`)."""
    return (_folder("flexnet") / "starters" / f"{kind}{_SUFFIX}").read_text(encoding="utf-8")
