"""Tests of the scripts under benchmarks/ that compute rather than time (no timings are asserted);
``load_benchmark`` imports one as its own module."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def load_benchmark(name: str) -> ModuleType:
    """The script ``BENCHMARKS/<name>.py`` as a module, its folder on ``sys.path`` as when it is run (for
    the scripts' imports of each other, e.g. ``machine``)."""
    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
