"""Every ``python`` block of the docs runs: each page's blocks in order, in one namespace, in a temp dir.

Blocks marked ``{ .slow }`` run only in the ``slow`` set (``pytest -m slow``), together with the page's
other blocks; blocks marked ``{ .no-run }`` need a real Crazyflie and are only compiled.
"""

from __future__ import annotations

import os
import sys
import types
from pathlib import Path

import pytest

from tests.docs.blocks import DOCS, CodeBlock, page_blocks, pages

REPO = DOCS.parent


def _python_blocks(page: Path) -> list[CodeBlock]:
    """The page's python blocks."""
    return [block for block in page_blocks(page) if block.language in ("python", "py")]


# Optional extras some pages use, by the top-level module whose absence means the extra is missing.
_EXTRAS = {"pyspiel": "openspiel", "open_spiel": "openspiel", "onnx": "export", "onnxruntime": "export",
           "ray": "ray", "pettingzoo": "pettingzoo", "gymnasium": "pettingzoo"}


def _missing_extra(error: BaseException | None) -> str | None:
    """The extra whose missing module caused ``error`` (anywhere in its cause chain), else None."""
    while error is not None:
        if isinstance(error, ModuleNotFoundError) and error.name:
            return _EXTRAS.get(error.name.split(".")[0])
        error = error.__cause__ or error.__context__
    return None


def _run_page(blocks: list[CodeBlock], path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Exec ``blocks`` in order in one namespace with ``path`` as the working directory."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(path)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setattr(sys, "argv", ["docs-example"])
    # A real module, so that classes defined in an example (dataclasses, pickling) find their module.
    module = types.ModuleType("docs_example")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    namespace = module.__dict__
    try:
        for block in blocks:
            code = compile(block.source, block.label, "exec")
            try:
                exec(code, namespace)
            except Exception as error:  # name the block; the traceback points into it
                extra = _missing_extra(error)
                if extra is not None:
                    pytest.skip(f"{block.label} needs the '{extra}' extra (scripts/setup.sh installs it)")
                raise AssertionError(f"docs example {block.label} failed: {error!r}") from error
    finally:
        plt.close("all")


# Pages run as one script in a subprocess by their own test instead (test_custom_oracle.py).
_AS_SCRIPT = {DOCS / "tutorials" / "custom-oracle.md"}
_PAGES = [page for page in pages() if _python_blocks(page) and page not in _AS_SCRIPT]
_IDS = [str(page.relative_to(DOCS)) for page in _PAGES]


@pytest.mark.parametrize("page", _PAGES, ids=_IDS)
def test_page_examples_run(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The page's blocks that are neither slow nor no-run execute without error, in order."""
    blocks = [block for block in _python_blocks(page) if not block.markers]
    if not blocks:
        pytest.skip(f"{page.relative_to(DOCS)} has only slow or no-run examples")
    _run_page(blocks, tmp_path, monkeypatch)


_SLOW = [page for page in _PAGES if any("slow" in block.markers for block in _python_blocks(page))]


@pytest.mark.slow
@pytest.mark.timeout(1800)  # the train-and-export page trains 3M frames: minutes, more on a loaded machine
@pytest.mark.parametrize("page", _SLOW, ids=[str(page.relative_to(DOCS)) for page in _SLOW])
def test_page_examples_run_with_slow_ones(page: Path, tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """All runnable blocks of the page, slow ones included, execute in order."""
    blocks = [block for block in _python_blocks(page) if "no-run" not in block.markers]
    _run_page(blocks, tmp_path, monkeypatch)


def test_no_run_blocks_compile_and_are_hardware_only() -> None:
    """Blocks that are never run are at least valid Python, and only the hardware page has them."""
    skipped = [block for page in _PAGES for block in _python_blocks(page) if "no-run" in block.markers]
    for block in skipped:
        compile(block.source, block.label, "exec")
    assert {block.page.name for block in skipped} <= {"hardware.md"}, [block.label for block in skipped]


def test_python_blocks_are_found() -> None:
    """The collector sees the tutorials' examples (a broken fence parser would silently run nothing)."""
    tutorials = [block for page in _PAGES if page.parent.name == "tutorials"
                 for block in _python_blocks(page)]
    assert len({block.page for block in tutorials}) >= 6, _IDS
    markers = {marker for page in _PAGES for block in _python_blocks(page) for marker in block.markers}
    assert markers <= {"slow", "no-run"}
