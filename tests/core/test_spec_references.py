"""Every ``§`` cited in the repository resolves to a section of docs/spec.md, the project's spec.

A citation is ``§`` followed by a section number (``§5.2``, ``§8.5.6``, ``§14``) or a range
(``§8.2–8.3``, ``§4–5``: both ends are checked). Sections of the official assignment PDFs
(``challenge_c4.pdf §2``, ``PDF §4``) are not the spec's and are left out.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "docs" / "spec.md"
SCANNED = ("*.py", "*.md", "*.ipynb", "*.toml", "*.txt")
SKIPPED_PARTS = {".git", "generated", "__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis", "build", "results"}

_NUMBER = r"\d+(?:\.\d+)*"
CITATION = re.compile(rf"(?<![Pp][Dd][Ff] )§\s?({_NUMBER})(?:\s?[–-]\s?({_NUMBER}))?")
HEADING = re.compile(rf"^#{{2,4}} ({_NUMBER})\.? ", re.MULTILINE)


def spec_sections() -> set[str]:
    """The section numbers of docs/spec.md's headings (``## 8.`` → ``8``, ``#### 8.5.6`` → ``8.5.6``)."""
    return set(HEADING.findall(SPEC.read_text(encoding="utf-8")))


def scanned_files() -> list[Path]:
    files = {p for pattern in SCANNED for p in ROOT.rglob(pattern)}
    return sorted(p for p in files if p.is_file() and not SKIPPED_PARTS & set(p.relative_to(ROOT).parts))


def citations(text: str) -> list[str]:
    """Every section number cited in a text (both ends of a range)."""
    return [number for match in CITATION.finditer(text) for number in match.groups() if number]


def test_the_spec_has_its_numbered_sections() -> None:
    sections = spec_sections()
    assert {str(n) for n in range(16)} <= sections  # §0 … §15
    assert {"2.2", "5.2", "7.2", "8.5.6"} <= sections


def test_every_cited_section_exists_in_the_spec() -> None:
    sections = spec_sections()
    cited: dict[str, list[str]] = {}
    for path in scanned_files():
        for number in citations(path.read_text(encoding="utf-8", errors="replace")):
            cited.setdefault(number, []).append(str(path.relative_to(ROOT)))
    assert len(cited) >= 30, "the scan found too few citations: is the pattern still right?"
    missing = {number: sorted(set(where)) for number, where in cited.items() if number not in sections}
    assert not missing, f"§ numbers that are not sections of docs/spec.md: {missing}"


def test_the_citation_pattern() -> None:
    text = "see §5.2, §8.2–8.3 and §4-5; challenge_c4.pdf §2 and PDF §4 are not ours; §14."
    assert citations(text) == ["5.2", "8.2", "8.3", "4", "5", "14"]
