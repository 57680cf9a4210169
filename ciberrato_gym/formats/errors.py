"""The one error type of the file formats: it names the file, element and attribute at fault."""

from __future__ import annotations


class FormatError(ValueError):
    """A CiberRato file (lab, grid, parameters, map, path, trace) that cannot be used.

    ``str(err)`` reads ``FILE: <Element> Attribute: what is wrong`` so that a student sees at
    once which line of which file to fix.
    """

    def __init__(
        self,
        source: str,
        message: str,
        element: str | None = None,
        attribute: str | None = None,
    ) -> None:
        self.source = source
        self.element = element
        self.attribute = attribute
        self.message = message
        where = source
        if element:
            where += f": <{element}>"
        if attribute:
            where += f" {attribute}"
        super().__init__(f"{where}: {message}")


class FormatWarning(UserWarning):
    """Something in a CiberRato file that the official parser accepts but is probably a mistake.

    For example an element with a misspelt tag (``<Traget>``): the official parser skips it, and so
    does this one, but it says so once, naming the file, the element and its line.
    """
