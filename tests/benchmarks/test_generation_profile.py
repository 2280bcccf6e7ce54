"""benchmarks/generation_profile.py: its timers still find every part they wrap in the library."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "generation_profile.py"


def _module():
    sys.path.insert(0, str(SCRIPT.parent))  # its ``machine`` import, as when it is run
    spec = importlib.util.spec_from_file_location("generation_profile", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_timers_wrap_and_restore_every_part() -> None:
    """A renamed or moved method makes ``installed`` fail at once (the profile's worker processes then
    died before reporting, and the parent waited forever); inherited methods are wrapped where defined."""
    from skyduel.oracles.ppo.checkpoint_scoring import CheckpointScoring
    from skyduel.oracles.ppo.oracle import PPOOracle

    originals = (PPOOracle.train, CheckpointScoring._score_many, CheckpointScoring._recheck_finalists)
    timers = _module().Timers()
    with timers.installed():
        assert PPOOracle._score_many is not originals[1]
        assert PPOOracle._recheck_finalists is not originals[2]
    assert (PPOOracle.train, CheckpointScoring._score_many, CheckpointScoring._recheck_finalists) == originals
    assert "_score_many" not in PPOOracle.__dict__
