"""``mkdocs build --strict`` succeeds: every nav page exists, links resolve, the API reference renders."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.skipif(importlib.util.find_spec("mkdocs") is None
                    or importlib.util.find_spec("mkdocstrings_handlers") is None,
                    reason="mkdocs/mkdocstrings are not installed: pip install -e '.[docs]' "
                           "(scripts/setup.sh installs them)")
def test_mkdocs_build_strict(tmp_path: Path) -> None:
    """The site builds with warnings as errors, and the API pages list members from ``__all__``."""
    site = tmp_path / "site"
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
                            cwd=REPO, capture_output=True, text=True, timeout=300,
                            env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    egta = (site / "reference" / "egta" / "index.html").read_text(encoding="utf-8")
    assert 'id="skyduel.egta.EmpiricalGame"' in egta and 'id="skyduel.egta.PSRO"' in egta
    solvers = (site / "reference" / "meta_solvers" / "index.html").read_text(encoding="utf-8")
    assert 'id="skyduel.meta_solvers.hedge"' in solvers
    assert 'id="skyduel.meta_solvers._validation' not in solvers  # private modules stay out
