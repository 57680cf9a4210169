"""A griffe extension for the API reference: the docstrings' reST roles as Markdown code.

Also a paragraph ending in ``::`` (reST's literal block marker) ends in one colon.

The docstrings are written for ``help()`` and the terminal in reST style (````x````,
``:class:`~a.B```); Markdown renders ````x```` as code already, and this turns each role into
the code span of its target's name (``~`` keeps the last component only, as Sphinx does).
"""

from __future__ import annotations

import re
from typing import Any

from griffe import Extension

_ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|exc|obj):`(~?)([^`]+)`")
_LITERAL_BLOCK = re.compile(r"(\S)::\n")  # "the environments::" + an indented block: "the environments:"


def _code(match: re.Match[str]) -> str:
    name = match.group(2)
    return f"`{name.rsplit('.', 1)[-1] if match.group(1) else name}`"


class RestRoles(Extension):
    """Rewrites every object's docstring as it is loaded."""

    def on_instance(self, *, node: Any, obj: Any, agent: Any, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = _LITERAL_BLOCK.sub(r"\1:\n", _ROLE.sub(_code, obj.docstring.value))
