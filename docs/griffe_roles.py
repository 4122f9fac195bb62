"""A griffe extension for the API pages: flexnet's docstrings are numpydoc with
reStructuredText roles (:func:`flexnet.analysis.zeros`) and literals
(``text``); Markdown shows them as code."""

from __future__ import annotations

import re

import griffe

_ROLE = re.compile(
    r":(?:py:)?(?:func|class|mod|meth|attr|data|obj|exc|const|ref|term):`(~?)([^`<]+?)(?:\s*<[^>]+>)?`"
)
_LITERAL = re.compile(r"``([^`]+)``")
_LITERAL_BLOCK = re.compile(r"(\S)::\n")


def _markdown(text: str) -> str:
    def role(match: re.Match) -> str:
        target = match.group(2).strip()
        return f"`{target.rsplit('.', 1)[-1] if match.group(1) else target}`"

    text = _ROLE.sub(role, text)
    text = _LITERAL.sub(r"`\1`", text)
    return _LITERAL_BLOCK.sub(r"\1:\n", text)


class RstRoles(griffe.Extension):
    """Rewrite each docstring's reST roles and literals as Markdown code."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = _markdown(obj.docstring.value)
