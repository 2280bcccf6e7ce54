"""Fenced ``python`` code blocks of the docs pages, in page order, with their run markers.

A block opens with a line of three or more backticks followed by ``python`` and optionally
``{ .slow }`` (runs only in the ``slow`` set) or ``{ .no-run }`` (never run: it needs hardware that a
test machine does not have); those are attribute lists that mkdocs' superfences renders unchanged.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

__all__ = ["DOCS", "CodeBlock", "page_blocks", "pages"]

DOCS = Path(__file__).resolve().parents[2] / "docs"
_OPEN = re.compile(r"^(?P<indent> *)(?P<fence>`{3,})\s*(?P<info>[^`]*)$")
_CLASSES = re.compile(r"\{([^}]*)\}")
MARKERS = ("slow", "no-run")


@dataclasses.dataclass(frozen=True)
class CodeBlock:
    """One fenced block: its page, first line number, language, markers and source."""

    page: Path
    line: int
    language: str
    markers: frozenset[str]
    source: str

    @property
    def label(self) -> str:
        """``page.md:line`` for error messages."""
        return f"{self.page.relative_to(DOCS)}:{self.line}"


def _parse_info(info: str) -> tuple[str, frozenset[str]]:
    """Return the language and the ``.class`` markers of a fence's info string."""
    classes: set[str] = set()
    for group in _CLASSES.findall(info):
        classes.update(token[1:] for token in group.split() if token.startswith("."))
    words = _CLASSES.sub(" ", info).split()
    language = words[0] if words else ""
    if language.startswith("."):  # ``{.python .slow}`` form
        language = ""
    if not language:
        named = [c for c in classes if c not in MARKERS]
        language = named[0] if named else ""
    return language, frozenset(classes & set(MARKERS))


def page_blocks(page: Path) -> list[CodeBlock]:
    """Return every fenced block of ``page`` in order (any language)."""
    lines = page.read_text(encoding="utf-8").splitlines()
    blocks: list[CodeBlock] = []
    index = 0
    while index < len(lines):
        match = _OPEN.match(lines[index])
        if not match:
            index += 1
            continue
        indent, fence = len(match["indent"]), match["fence"]
        language, markers = _parse_info(match["info"])
        body: list[str] = []
        end = index + 1
        while end < len(lines) and not lines[end].strip().startswith(fence):
            body.append(lines[end][indent:] if lines[end][:indent].strip() == "" else lines[end])
            end += 1
        if end == len(lines):
            raise ValueError(f"{page}:{index + 1}: code fence is never closed")
        blocks.append(CodeBlock(page, index + 1, language, markers, "\n".join(body) + "\n"))
        index = end + 1
    return blocks


def pages() -> list[Path]:
    """Every markdown page under docs/, sorted."""
    return sorted(DOCS.rglob("*.md"))
