"""Reading a mechanism file safely: size, encoding, YAML without object
construction or aliases, and a map from field paths to line numbers."""

from __future__ import annotations

from importlib.resources.abc import Traversable
from os import PathLike
from pathlib import Path
from typing import Any

import yaml

from flexnet.errors import Problem, SchemaError

__all__ = ["MAX_FILE_BYTES", "MAX_DEPTH", "read_yaml", "parse_yaml", "line_of"]

#: Largest mechanism file accepted [bytes]; real ones are a few kB.
MAX_FILE_BYTES = 10 * 1024 * 1024


def read_yaml(path: str | PathLike[str] | Traversable) -> tuple[dict[str, Any], dict[str, int]]:
    """Read a mechanism file.

    Parameters
    ----------
    path
        A file path, or a packaged resource (a shipped mechanism, see
        :func:`flexnet.format.library.resolve`).

    Returns
    -------
    data, lines
        The parsed mapping and a map ``"stages.2.mass" -> line`` (1-based).

    Raises
    ------
    SchemaError
        When the file is missing, empty, over 10 MB, not UTF-8, not YAML,
        uses anchors/aliases, nests deeper than :data:`MAX_DEPTH`, repeats a
        key within a mapping, or is not a mapping at the top.
    """
    if isinstance(path, (str, PathLike)):
        path = Path(path)
    name = str(path)
    raw = _read_bytes(path, name)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SchemaError(
            [Problem("", f"the file is not UTF-8 text (byte {exc.start} cannot be decoded)")],
            file=name,
        ) from None
    return parse_yaml(text, file=name)


def _too_large(size: int, name: str) -> SchemaError:
    return SchemaError(
        [Problem("", f"the file is {size / 1e6:.1f} MB; mechanism files are limited to 10 MB")], file=name
    )


def _read_bytes(path: Path | Traversable, name: str) -> bytes:
    """The file's bytes, refusing files over :data:`MAX_FILE_BYTES` before reading them where the
    size is known (a resource inside an archive is read, then measured)."""
    try:
        if isinstance(path, Path) and path.stat().st_size > MAX_FILE_BYTES:
            raise _too_large(path.stat().st_size, name)
        raw = path.read_bytes()
    except OSError as exc:
        raise SchemaError([Problem("", f"cannot read the file ({exc.strerror})")], file=name) from None
    if len(raw) > MAX_FILE_BYTES:
        raise _too_large(len(raw), name)
    return raw


def parse_yaml(text: str, file: str | None = None) -> tuple[dict[str, Any], dict[str, int]]:
    """Parse mechanism YAML text; see :func:`read_yaml`.

    The text is composed once by a loader that refuses anchors, aliases and
    nesting deeper than :data:`MAX_DEPTH` as it meets them, so time and
    memory stay linear in the size of the text.  Repeated keys in a mapping,
    which YAML would silently merge (the last one winning), are errors.
    """
    if len(text) > MAX_FILE_BYTES or len(text.encode("utf-8", "replace")) > MAX_FILE_BYTES:
        raise SchemaError(
            [Problem("", "the text is over 10 MB; mechanism files are limited to 10 MB")], file=file
        )
    if not text.strip():
        raise SchemaError([Problem("", "the file is empty; expected a mechanism description")], file=file)
    loader = None
    try:
        loader = _Loader(text)
        node = loader.get_single_node()
        _reject_duplicate_keys(node, file)
        data = loader.construct_document(node) if node is not None else None
    except _Refused as exc:
        raise SchemaError([Problem("", exc.message, exc.line)], file=file) from None
    except yaml.YAMLError as exc:
        raise SchemaError(
            [Problem("", f"malformed YAML: {_reason(exc)}", _line(exc, text))], file=file
        ) from None
    finally:
        if loader is not None:
            loader.dispose()
    if not isinstance(data, dict):
        kind = type(data).__name__ if data is not None else "nothing"
        raise SchemaError(
            [Problem("", f"expected a mapping of sections at the top, found {kind}", 1)], file=file
        )
    lines: dict[str, int] = {}
    _index_lines(node, "", lines)
    return data, lines


#: Deepest nesting of mappings and lists accepted; mechanism files use about 5.
MAX_DEPTH = 64


class _Refused(Exception):
    def __init__(self, message: str, line: int):
        self.message = message
        self.line = line


#: Explicit tags accepted; others (``!!float``, ``!!binary``, ``!custom``) have
#: no use in a mechanism file, and PyYAML's constructors for them fail on
#: malformed values with arbitrary exceptions.
_ALLOWED_TAGS = {"tag:yaml.org,2002:str", "tag:yaml.org,2002:seq", "tag:yaml.org,2002:map"}


class _Loader(yaml.SafeLoader):
    """The safe loader, refusing anchors, aliases, explicit tags and deep
    nesting while composing, and reading dates as plain text.

    Rejecting anchors and aliases outright bounds time and memory against
    alias bombs ("billion laughs"); a mechanism file has no use for them.
    """

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        line = event.start_mark.line + 1
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise _Refused("YAML anchors and aliases (&, *) are not supported in mechanism files", line)
        tag = getattr(event, "tag", None)
        if tag is not None and tag not in _ALLOWED_TAGS:
            written = tag.replace("tag:yaml.org,2002:", "!!")
            raise _Refused(
                f"the YAML tag `{written}` is not supported in mechanism files (write plain values)", line
            )
        if self._depth >= MAX_DEPTH:
            raise _Refused(f"lists and mappings nested deeper than {MAX_DEPTH} levels", line)
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# A mechanism file holds no dates: `2001-13-45` stays text (and is then not a number).
_Loader.add_constructor("tag:yaml.org,2002:timestamp", yaml.SafeLoader.construct_yaml_str)


def _reason(exc: yaml.YAMLError) -> str:
    parts = [getattr(exc, "context", None), getattr(exc, "problem", None)]
    reason = ", ".join(p for p in parts if p) or str(exc).splitlines()[0]
    if isinstance(exc, yaml.reader.ReaderError):
        code = f"U+{exc.character:04X}" if isinstance(exc.character, int) else repr(exc.character)
        reason = f"the control character {code} is not allowed in YAML text"
    return reason


def _line(exc: yaml.YAMLError, text: str) -> int | None:
    mark = getattr(exc, "problem_mark", None)
    if mark is not None:
        return mark.line + 1
    if isinstance(exc, yaml.reader.ReaderError):
        return text.count("\n", 0, exc.position) + 1
    return None


def _reject_duplicate_keys(node: yaml.Node | None, file: str | None) -> None:
    """Raise a SchemaError listing every key repeated within one mapping."""
    problems: list[Problem] = []
    stack = [(node, "")]
    while stack:
        current, prefix = stack.pop()
        if isinstance(current, yaml.MappingNode):
            first: dict[str, int] = {}
            for key, value in current.value:
                path = _join(prefix, key)
                line = key.start_mark.line + 1
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if key.value in first:
                        problems.append(
                            Problem(
                                path,
                                f"duplicate key `{key.value}` (first given on line {first[key.value]}); "
                                "YAML would silently keep only the last one",
                                line,
                            )
                        )
                    first.setdefault(key.value, line)
                stack.append((value, path))
        elif isinstance(current, yaml.SequenceNode):
            stack.extend(
                (item, f"{prefix}.{i}" if prefix else str(i)) for i, item in enumerate(current.value)
            )
    if problems:
        problems.sort(key=lambda p: p.line or 0)
        raise SchemaError(problems, file=file)


def _join(prefix: str, key: yaml.Node) -> str:
    name = key.value if isinstance(key, yaml.ScalarNode) else "[key]"
    return f"{prefix}.{name}" if prefix else str(name)


def _index_lines(node: yaml.Node | None, prefix: str, lines: dict[str, int]) -> None:
    if node is None:
        return
    lines.setdefault(prefix, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            path = _join(prefix, key)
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
