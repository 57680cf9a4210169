"""MkDocs hooks of the docs site (``mkdocs.yml``): repository links, and the API reference's module list.

The pages are also read on the repository host, where ``../reference/…`` or
``../ciberrato_gym/mazes/README.md`` are good links. The site holds only ``docs/``, so such a
link is checked to exist in the repository (a missing one is a warning, which ``mkdocs build
--strict`` turns into a failure) and then points at the file on the repository host
(``extra.source_url`` in ``mkdocs.yml``), or, without one, becomes the file's path as code.

The API reference documents every top-level module of ``ciberrato_gym``: the modules no page of
``docs/api/`` names are added to ``api/index.md`` where it says ``<!-- api:other-modules -->``.
"""

from __future__ import annotations

import logging
import pkgutil
import posixpath
import re
from pathlib import Path
from typing import Any

log = logging.getLogger("mkdocs.hooks.repository_links")
LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s#]+)(#[^)\s]*)?\)")


OTHER_MODULES = "<!-- api:other-modules -->"
DIRECTIVE = re.compile(r"^::: (ciberrato_gym(?:\.\w+)*)", re.MULTILINE)


def top_level_modules(root: Path) -> list[str]:
    """``ciberrato_gym.X`` for every module and package of the source tree (not ``__main__``)."""
    found = pkgutil.iter_modules([str(root / "ciberrato_gym")])
    return sorted(f"ciberrato_gym.{m.name}" for m in found if not m.name.startswith("_"))


def documented(api_dir: Path) -> set[str]:
    """The modules a ``::: name`` directive of ``docs/api/*.md`` documents (and their parents)."""
    names = {m for page in api_dir.glob("*.md") for m in DIRECTIVE.findall(page.read_text(encoding="utf-8"))}
    return names | {".".join(n.split(".")[:2]) for n in names if n.count(".") > 1}


def undocumented(root: Path) -> list[str]:
    """The top-level modules no API page names, in order."""
    api_dir = root / "docs" / "api"
    covered = {n for n in documented(api_dir) if n.count(".") == 1}
    return [m for m in top_level_modules(root) if m not in covered]


def _outside(target: str) -> bool:
    return "://" not in target and not target.startswith(("mailto:", "/"))


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    docs_dir = Path(config["docs_dir"]).resolve()
    root = docs_dir.parent
    if OTHER_MODULES in markdown:
        blocks = [f"::: {name}\n    options:\n      show_submodules: true\n" for name in undocumented(root)]
        markdown = markdown.replace(OTHER_MODULES, "\n".join(blocks) or "(none: every module has its page)")
    source = (docs_dir / page.file.src_path).parent
    base = (config.get("extra") or {}).get("source_url", "").rstrip("/")

    def rewrite(match: re.Match[str]) -> str:
        bang, text, target, anchor = match.group(1), match.group(2), match.group(3), match.group(4) or ""
        if not _outside(target):
            return match.group(0)
        resolved = Path(posixpath.normpath(str(source / target)))
        if resolved.is_relative_to(docs_dir):
            return match.group(0)  # a page or picture of the site: MkDocs checks it
        if not resolved.exists():
            log.warning("%s links to %s, which is not in the repository", page.file.src_path, target)
            return match.group(0)
        relative = resolved.relative_to(root).as_posix()
        if base:
            kind = "tree" if resolved.is_dir() else "blob"
            return f"{bang}[{text}]({base}/{kind}/main/{relative}{anchor})"
        return f"{text} (`{relative}`)" if text.strip("`") != relative else f"`{relative}`"

    return LINK.sub(rewrite, markdown)
