"""Adaptive evaluation: episodes go to open decisions, the budget holds, a stopped run resumes exactly."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import pytest

from skyduel.egta import EmpiricalGame
from skyduel.egta.adaptive import (
    AdaptiveEvaluationConfig,
    engine_player,
    evaluate_adaptive,
    grouped_player,
    plan_round,
)
from skyduel.egta.evaluation import Matchup, matchup_rng
from skyduel.errors import ConfigError
from skyduel.game import PURSUIT_EVASION, MatchupPlayer
from tests.egta.fake_env import FakePolicy, fake_env_factory, fake_initial_conditions

# True pursuer win probabilities: one coin flip (P1 vs E1), one near 0.5 (P2 vs E0), the rest clear.
RATES = np.array([[0.95, 0.05, 0.10],
                  [0.90, 0.50, 0.15],
                  [0.56, 0.97, 0.85]])


def _game(rates: np.ndarray = RATES) -> EmpiricalGame:
    """Empty game with one member per row/column of ``rates``."""
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for i in range(rates.shape[0]):
        game.add_member(name=f"P{i}", role="pursuer")
    for j in range(rates.shape[1]):
        game.add_member(name=f"E{j}", role="evader")
    return game


def _binomial_player(rates: np.ndarray, seed: int = 0):
    """Play blocks as binomial draws at the true rates, each block seeded like the engine's."""

    def play(matchups: Sequence[Matchup]) -> pd.DataFrame:
        rows = []
        for m in matchups:
            p = rates[int(m.pursuer[1:]), int(m.evader[1:])]
            wins = int(matchup_rng(seed, m).binomial(m.episodes, p))
            rows.append({"pursuer": m.pursuer, "evader": m.evader, "episodes": m.episodes,
                         "capture": wins, "escape": m.episodes - wins, "pursuer_oob": 0, "evader_oob": 0,
                         "payoff_sum": float(2 * wins - m.episodes), "payoff_sq_sum": float(m.episodes)})
        return pd.DataFrame(rows)

    return play


def test_config_checks_name_the_bad_field() -> None:
    """Bad values and unknown keys raise ConfigError naming them."""
    with pytest.raises(ConfigError, match="batch_episodes"):
        AdaptiveEvaluationConfig(batch_episodes=0)
    with pytest.raises(ConfigError, match="target_half_width"):
        AdaptiveEvaluationConfig(target_half_width=0.7)
    with pytest.raises(ConfigError, match="unknown"):
        AdaptiveEvaluationConfig(decisions=("threshold", "elo"))
    with pytest.raises(ConfigError, match="unknown keys"):
        AdaptiveEvaluationConfig.from_dict({"budget": 3})
    assert AdaptiveEvaluationConfig.from_dict({"decisions": ["threshold"]}).decisions == ("threshold",)


def test_threshold_decisions_get_the_episodes_and_the_budget_is_far_below_the_fixed_600() -> None:
    """Clear matchups stop at the first round; the near-0.5 ones get the rest; every sign comes out right."""
    game = _game()
    config = AdaptiveEvaluationConfig(decisions=("threshold",), target_half_width=0.03, max_episodes=1000)
    result = evaluate_adaptive(game, _binomial_player(RATES), config)
    counts = game.episode_counts().to_numpy()
    assert result.stopped == "resolved" and result.episodes == counts.sum()
    clear = np.abs(RATES - 0.5) > 0.3
    assert np.all(counts[clear] == 64)
    assert counts[1, 1] >= 900  # the true coin flip runs (nearly) to the 1000-episode cap
    assert counts.sum() < 0.5 * 600 * RATES.size
    low, high = game.win_rate_interval(level=config.decision_level)
    decided = (low.to_numpy() > 0.5) | (high.to_numpy() < 0.5)
    assert decided.sum() == RATES.size - 1  # all but the coin flip
    assert np.all((game.win_rates().to_numpy() > 0.5)[decided] == (RATES > 0.5)[decided])


def test_budget_caps_the_table_and_ranking_decisions_add_work() -> None:
    """Total episodes never exceed the budget; ranking and best-response decisions open more matchups."""
    game = _game()
    result = evaluate_adaptive(game, _binomial_player(RATES), AdaptiveEvaluationConfig(), budget=1500)
    assert result.stopped == "budget" and result.episodes <= 1500
    assert (result.rounds["total_episodes"].diff().dropna() > 0).all()
    everything, only_threshold = _game(), _game()
    full = evaluate_adaptive(everything, _binomial_player(RATES), AdaptiveEvaluationConfig())
    threshold = evaluate_adaptive(only_threshold, _binomial_player(RATES),
                                  AdaptiveEvaluationConfig(decisions=("threshold",)))
    assert full.episodes > threshold.episodes
    first_round = plan_round(_game(), AdaptiveEvaluationConfig(initial_episodes=10), budget_left=35)
    assert [m.episodes for m in first_round] == [10, 10, 10, 5]


def test_a_stopped_run_resumes_to_the_same_table(tmp_path) -> None:
    """Kill after round 2 (the game was saved by ``on_round``), resume from disk: identical entries."""
    config = AdaptiveEvaluationConfig(target_half_width=0.04)
    whole = _game()
    evaluate_adaptive(whole, _binomial_player(RATES), config)

    class KilledError(Exception):
        pass

    def save_then_die(game: EmpiricalGame, round_index: int) -> None:
        game.save(tmp_path / "game")
        if round_index == 2:
            raise KilledError

    with pytest.raises(KilledError):
        evaluate_adaptive(_game(), _binomial_player(RATES), config, on_round=save_then_die)
    resumed = EmpiricalGame.load(tmp_path / "game")
    evaluate_adaptive(resumed, _binomial_player(RATES), config)
    key = ["pursuer", "evader"]
    assert whole.entries().sort_values(key).reset_index(drop=True).equals(
        resumed.entries().sort_values(key).reset_index(drop=True))


def test_engine_player_runs_the_evaluation_engine() -> None:
    """With the matchup engine on the fake duel, rounds are recorded and the coin flips get more games."""
    policies = {f"P{k}": FakePolicy(f"P{k}", "pursuer", s) for k, s in enumerate((-0.4, 0.0))}
    policies |= {f"E{k}": FakePolicy(f"E{k}", "evader", s) for k, s in enumerate((-0.4, 0.0))}
    game = EmpiricalGame(scheme=PURSUIT_EVASION)
    for name, policy in policies.items():
        game.add_member(name=name, role=policy.role)
    play = engine_player(MatchupPlayer(fake_env_factory, fake_initial_conditions), policies, seed=1,
                         max_games=100)
    config = AdaptiveEvaluationConfig(initial_episodes=40, batch_episodes=40, decisions=("threshold",))
    result = evaluate_adaptive(game, play, config, budget=1200)
    counts = game.episode_counts()
    assert result.episodes == counts.to_numpy().sum() <= 1200
    assert counts.loc["P1", "E1"] >= counts.loc["P1", "E0"]


def test_grouped_player_fits_a_one_count_per_call_backend() -> None:
    """Blocks are grouped by (episodes, first episode); each group gets its own seed, stable on replay."""
    calls = []

    def evaluate_pairs(pairs: list[tuple[str, str]], episodes: int, seed: int) -> pd.DataFrame:
        calls.append((tuple(pairs), episodes, seed))
        return pd.DataFrame({"pursuer": [p for p, _ in pairs], "evader": [e for _, e in pairs],
                             "episodes": episodes, "capture": episodes, "escape": 0, "pursuer_oob": 0,
                             "evader_oob": 0})

    play = grouped_player(evaluate_pairs, seed=5)
    blocks = [Matchup("P0", "E0", 8, 64), Matchup("P1", "E0", 8, 64), Matchup("P0", "E1", 8, 72)]
    frame = play(blocks)
    assert len(frame) == 3 and len(calls) == 2
    assert calls[0][0] == (("P0", "E0"), ("P1", "E0")) and calls[0][2] != calls[1][2]
    play(blocks)
    assert calls[2:] == calls[:2]
