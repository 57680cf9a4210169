"""What the commands' argument parsers share: help texts in plain words and checks of numeric flags.

Module docstrings are written in reStructuredText for the API reference; ``--help`` shows them
to a user at a terminal, so :func:`plain` drops the markup (````x```` → ``x``, ``:func:`~a.b``` → ``b``).
A numeric flag out of range is a ``ValueError`` naming the flag, which
:func:`ciberrato_gym.errors.guarded` prints as one ``error:`` line with exit status 2.
"""

from __future__ import annotations

import re

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")  # :func:`~ciberrato_gym.replay.logs.replay_log`
_LITERAL = re.compile(r"``([^`]+)``")


def plain(text: str) -> str:
    """``text`` without reST markup: literals unquoted, roles reduced to their target's name."""

    def role(match: re.Match[str]) -> str:
        target = match.group(1)
        return target.rsplit(".", 1)[-1] if match.group(0).startswith(":") and "`~" in match.group(0) else target

    return _LITERAL.sub(r"\1", _ROLE.sub(role, text))


def description(doc: str | None) -> str:
    """A command's ``--help`` description: the first paragraph of its module docstring, plain."""
    return plain((doc or "").strip().split("\n\n")[0])


def at_least(flag: str, value: int, minimum: int) -> int:
    """``value`` if it is ≥ ``minimum``, else a one-line ``ValueError`` naming ``flag``."""
    if value < minimum:
        raise ValueError(f"{flag} must be at least {minimum}, got {value}")
    return value
