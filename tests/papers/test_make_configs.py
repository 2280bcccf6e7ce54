"""papers/amspbh/make_configs.py: the committed configs are the ones the presets write today."""

from __future__ import annotations

from tests.papers import SCRIPTS, load_module


def test_the_committed_configs_match_the_presets() -> None:
    make_configs = load_module(SCRIPTS.parent / "make_configs.py")
    stale = [str(path.relative_to(make_configs.HERE)) for path, text in make_configs.configs().items()
             if not path.is_file() or path.read_text() != text]
    assert not stale, f"run `python papers/amspbh/make_configs.py`: {stale} differ from the presets"
