"""Reading a mechanism file safely: size, encoding, YAML without object
construction or aliases, and a map from field paths to line numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import Problem, SchemaError

__all__ = ["MAX_FILE_BYTES", "read_yaml", "parse_yaml"]

#: Largest mechanism file accepted [bytes]; real ones are a few kB.
MAX_FILE_BYTES = 10 * 1024 * 1024


def read_yaml(path: str | Path) -> tuple[dict[str, Any], dict[str, int]]:
    """Read a mechanism file.

    Returns
    -------
    data, lines
        The parsed mapping and a map ``"stages.2.mass" -> line`` (1-based).

    Raises
    ------
    SchemaError
        When the file is missing, empty, over 10 MB, not UTF-8, not YAML,
        uses anchors/aliases, or is not a mapping at the top.
    """
    path = Path(path)
    name = str(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise SchemaError([Problem("", f"cannot read the file ({exc.strerror})")], file=name) from None
    if size > MAX_FILE_BYTES:
        raise SchemaError(
            [Problem("", f"the file is {size / 1e6:.1f} MB; mechanism files are limited to 10 MB")],
            file=name,
        )
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SchemaError(
            [Problem("", f"the file is not UTF-8 text (byte {exc.start} cannot be decoded)")],
            file=name,
        ) from None
    return parse_yaml(text, file=name)


def parse_yaml(text: str, file: str | None = None) -> tuple[dict[str, Any], dict[str, int]]:
    """Parse mechanism YAML text; see :func:`read_yaml`."""
    if not text.strip():
        raise SchemaError([Problem("", "the file is empty; expected a mechanism description")], file=file)
    try:
        _reject_aliases(text)
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except _AliasFound as exc:
        raise SchemaError(
            [Problem("", "YAML anchors and aliases (&, *) are not supported in mechanism files", exc.line)],
            file=file,
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        reason = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SchemaError([Problem("", f"malformed YAML: {reason}", line)], file=file) from None
    if not isinstance(data, dict):
        kind = type(data).__name__ if data is not None else "nothing"
        raise SchemaError(
            [Problem("", f"expected a mapping of sections at the top, found {kind}", 1)], file=file
        )
    lines: dict[str, int] = {}
    _index_lines(node, "", lines)
    return data, lines


class _AliasFound(Exception):
    def __init__(self, line: int):
        self.line = line


def _reject_aliases(text: str) -> None:
    """Scan the event stream (linear time, no expansion) for anchors or aliases.

    Rejecting them outright bounds time and memory against alias bombs
    ("billion laughs"); a mechanism file has no use for them.
    """
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        anchor = getattr(event, "anchor", None)
        if isinstance(event, yaml.AliasEvent) or anchor is not None:
            raise _AliasFound(event.start_mark.line + 1)


def _index_lines(node: yaml.Node | None, prefix: str, lines: dict[str, int]) -> None:
    if node is None:
        return
    lines.setdefault(prefix, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            path = f"{prefix}.{key.value}" if prefix else str(key.value)
            lines[path] = key.start_mark.line + 1
            _index_lines(value, path, lines)
            lines[path] = key.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _index_lines(item, f"{prefix}.{i}" if prefix else str(i), lines)


def line_of(lines: dict[str, int], path: str) -> int | None:
    """Line of ``path`` or of its nearest ancestor that has one."""
    while path:
        if path in lines:
            return lines[path]
        path = path.rpartition(".")[0]
    return None
