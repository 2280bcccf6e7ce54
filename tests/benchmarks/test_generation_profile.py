"""benchmarks/generation_profile.py: its timers still find every part they wrap in the library."""

from __future__ import annotations

from tests.benchmarks import load_benchmark


def test_the_timers_wrap_and_restore_every_part() -> None:
    """A renamed or moved method makes ``installed`` fail at once (the profile's worker processes then
    died before reporting, and the parent waited forever); inherited methods are wrapped where defined."""
    from skyduel.oracles.ppo.checkpoint_scoring import CheckpointScoring
    from skyduel.oracles.ppo.oracle import PPOOracle

    originals = (PPOOracle.train, CheckpointScoring._score_many, CheckpointScoring._recheck_finalists)
    timers = load_benchmark("generation_profile").Timers()
    with timers.installed():
        assert PPOOracle._score_many is not originals[1]
        assert PPOOracle._recheck_finalists is not originals[2]
    assert (PPOOracle.train, CheckpointScoring._score_many, CheckpointScoring._recheck_finalists) == originals
    assert "_score_many" not in PPOOracle.__dict__
