"""The fence parser of the docs tests finds blocks, their language, markers and dedented source."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.docs import blocks


def test_blocks_markers_and_indentation(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Plain, slow, no-run and indented (admonition) blocks are read as written."""
    monkeypatch.setattr(blocks, "DOCS", tmp_path)
    page = tmp_path / "page.md"
    page.write_text("text\n\n```python\nx = 1\n```\n\n```bash\nls\n```\n\n```python { .slow }\ny = 2\n```\n\n"
                    "!!! note\n    ```python { .no-run }\n    if True:\n        z = 3\n    ```\n",
                    encoding="utf-8")
    found = blocks.page_blocks(page)
    assert [(b.language, sorted(b.markers)) for b in found] == [
        ("python", []), ("bash", []), ("python", ["slow"]), ("python", ["no-run"])]
    assert found[0].source == "x = 1\n" and found[0].label == "page.md:3"
    assert found[3].source == "if True:\n    z = 3\n"


def test_unclosed_fence_is_an_error(tmp_path: Path) -> None:
    """A page whose fence never closes fails loudly instead of running nothing."""
    page = tmp_path / "broken.md"
    page.write_text("```python\nx = 1\n", encoding="utf-8")
    with pytest.raises(ValueError, match="never closed"):
        blocks.page_blocks(page)
