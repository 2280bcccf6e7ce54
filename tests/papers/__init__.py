"""Tests of the scripts under papers/amspbh/scripts; ``load_script`` imports one as its own module."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

SCRIPTS = Path(__file__).resolve().parents[2] / "papers" / "amspbh" / "scripts"


def load_script(name: str) -> ModuleType:
    """The script ``SCRIPTS/<name>.py`` as a module, its folder on ``sys.path`` as when it is run (for the
    scripts' ``_common`` import)."""
    if str(SCRIPTS) not in sys.path:
        sys.path.insert(0, str(SCRIPTS))
    return load_module(SCRIPTS / f"{name}.py")


def load_module(path: Path) -> ModuleType:
    """The Python file ``path`` as a module of its own (``amspbh_script_<stem>``)."""
    spec = importlib.util.spec_from_file_location(f"amspbh_script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
