"""Checkpoint selection: the oracle scores each segment's actor on the same games and returns the best one."""

from __future__ import annotations

import dataclasses

import pytest

from skyduel.errors import ConfigError
from skyduel.oracles import make_policy
from skyduel.oracles.ppo import NeuralPolicy, PPOConfig, PPOOracle
from skyduel.oracles.ppo.checkpoint_scoring import FINALIST_SEED_OFFSET
from skyduel.oracles.ppo.selection import (
    Candidate,
    choose_candidate,
    mixture_win_rate,
    opponent_win_rates,
    rank_candidates,
)
from skyduel.policy import Role


def _config(points: int) -> PPOConfig:
    """Tiny nets and rollouts, ``points`` scored checkpoints of 32 games."""
    return dataclasses.replace(PPOConfig.cpu(), actor_hidden=(16,), critic_hidden=(16,), num_envs=16,
                               rollout_steps=8, num_mini_batches=2, selection_points=points,
                               selection_games=32)


def test_the_kept_checkpoint_is_the_best_scored_one(tmp_path) -> None:
    """Three segments are scored; the returned policy re-scores to the best recorded win rate exactly."""
    oracle = PPOOracle(_config(3), progress=False, tensorboard=False)
    judges = [make_policy("hover", 32, None, 4), make_policy("circle", 32, None, 5)]
    opponents = [make_policy("hover", 16, None, 1), make_policy("circle", 16, None, 2)]
    policy = oracle.train("pursuer", opponents, [0.5, 0.5], frames=3 * 128, seed=2, log_dir=tmp_path,
                                  selection_opponents=judges)
    selection = policy.agent_state["metadata"]["selection"]
    rates = [candidate["win_rate"] for candidate in selection["candidates"]]
    assert [candidate["frames"] for candidate in selection["candidates"]] == [128, 256, 384]
    assert selection["win_rate"] == max(rates)
    assert selection["frames"] == selection["candidates"][rates.index(max(rates))]["frames"]
    again = mixture_win_rate(policy, "pursuer", judges, [0.5, 0.5], 32, seed=2)
    assert again == pytest.approx(selection["win_rate"])
    assert "selection/win_rate" in (tmp_path / "train_log.csv").read_text().splitlines()[0]


def test_without_selection_the_last_agent_is_kept() -> None:
    """selection_points = 0 (the paper): no selection record, every frame trained is counted."""
    oracle = PPOOracle(_config(0), progress=False, tensorboard=False)
    policy = oracle.train("pursuer", [make_policy("hover", 16, None, 1)], [1.0], frames=256, seed=0,
                                  selection_opponents=[make_policy("hover", 32, None, 3)])
    assert "selection" not in policy.agent_state["metadata"]
    assert policy.agent_state["frames"] == 256


def test_negative_selection_points_are_refused() -> None:
    """The error names the field."""
    with pytest.raises(ConfigError, match="selection_points"):
        dataclasses.replace(PPOConfig.cpu(), selection_points=-1)


def test_unknown_selection_conditions_are_refused() -> None:
    """Only the game's two conditions can score checkpoints; the error names the field."""
    with pytest.raises(ConfigError, match="selection_conditions"):
        dataclasses.replace(PPOConfig.cpu(), selection_conditions=("deployment",))
    with pytest.raises(ConfigError, match="selection_conditions"):
        dataclasses.replace(PPOConfig.cpu(), selection_conditions=())


def _candidate(win_rate: float, worst: float, frames: int) -> Candidate:
    """A scored checkpoint without an agent state."""
    return Candidate(frames, win_rate, {}, frames, worst)


def test_mixture_rule_keeps_the_first_best_mixture_score() -> None:
    """``mixture``: the highest mixture win rate wins, the earlier checkpoint on a tie, whatever the worst."""
    candidates = [_candidate(0.90, 0.2, 1), _candidate(0.95, 0.1, 2), _candidate(0.95, 0.9, 3)]
    assert choose_candidate(candidates).frames == 2


def test_worst_opponent_breaks_near_ties_within_the_tolerance() -> None:
    """``mixture_then_worst``: among checkpoints within the tolerance of the best mixture score the best
    worst-opponent score wins; one further below is not kept however robust it is."""
    candidates = [_candidate(0.96, 0.70, 1), _candidate(0.94, 0.85, 2), _candidate(0.80, 0.80, 3),
                  _candidate(0.93, 0.99, 4)]
    assert choose_candidate(candidates, "mixture_then_worst", 0.025).frames == 2
    assert choose_candidate(candidates, "mixture_then_worst", 0.03).frames == 4
    assert choose_candidate(candidates, "mixture_then_worst", 0.0).frames == 1
    with pytest.raises(ValueError, match="selection rule"):
        choose_candidate(candidates, "nash")


def test_per_opponent_rates_count_every_game_once() -> None:
    """Each game is charged to the opponent it drew; one opponent gives the mixture win rate exactly."""
    pursuer = make_policy("frpn", 32, None, 0)
    judges = [make_policy("hover", 32, None, 4), make_policy("apf", 32, None, 5)]
    rates, played = opponent_win_rates(pursuer, "pursuer", judges, 32, seed=3)
    assert played.sum() == 32 and (played > 0).all()
    assert ((rates >= 0) & (rates <= 1)).all()
    alone, count = opponent_win_rates(pursuer, "pursuer", judges[:1], 32, seed=3)
    assert count.tolist() == [32]
    assert alone[0] == mixture_win_rate(pursuer, "pursuer", judges[:1], [1.0], 32, seed=3)


JUDGES = (("hover", 4), ("circle", 5))
"""The selection opponents of the oracle tests (name, seed): 32 games each."""


def _robust_selection(config: PPOConfig, tmp_path) -> tuple[PPOOracle, NeuralPolicy, dict]:
    """Train a pursuer for ``selection_points`` x 128 frames against hover and circle evaders (0.3 / 0.7)
    under ``mixture_then_worst`` (tolerance 0.1); return the oracle, the policy and its selection record."""
    config = dataclasses.replace(config, selection_rule="mixture_then_worst", selection_tolerance=0.1)
    oracle = PPOOracle(config, progress=False, tensorboard=False)
    judges = [make_policy(name, 32, None, seed) for name, seed in JUDGES]
    opponents = [make_policy("hover", 16, None, 1), make_policy("circle", 16, None, 2)]
    policy = oracle.train("pursuer", opponents, [0.3, 0.7], frames=config.selection_points * 128,
                                  seed=2, log_dir=tmp_path, selection_opponents=judges)
    return oracle, policy, policy.agent_state["metadata"]["selection"]


def test_the_robust_rule_keeps_the_checkpoint_it_names(tmp_path) -> None:
    """The oracle scores every opponent of the support, logs the worst, and restores the checkpoint that
    ``choose_candidate`` picks from the recorded scores."""
    _, _, selection = _robust_selection(_config(3), tmp_path)
    assert selection["rule"] == "mixture_then_worst"
    scored = [_candidate(c["win_rate"], c["worst_win_rate"], c["frames"]) for c in selection["candidates"]]
    assert selection["frames"] == choose_candidate(scored, "mixture_then_worst", 0.1).frames
    for candidate in selection["candidates"]:
        rates = list(candidate["opponents"].values())
        assert len(rates) == 2 and candidate["worst_win_rate"] == min(rates)
    assert "selection/worst_win_rate" in (tmp_path / "train_log.csv").read_text().splitlines()[0]


def test_bad_selection_rules_are_refused() -> None:
    """The errors name the fields."""
    with pytest.raises(ConfigError, match="selection_rule"):
        dataclasses.replace(PPOConfig.cpu(), selection_rule="worst")
    with pytest.raises(ConfigError, match="selection_tolerance"):
        dataclasses.replace(PPOConfig.cpu(), selection_tolerance=1.5)


def test_rank_candidates_orders_by_the_rule() -> None:
    """Eligible checkpoints by worst opponent first, then the rest by mixture; the first is the choice."""
    candidates = [_candidate(0.80, 0.70, 1), _candidate(0.90, 0.50, 2), _candidate(0.88, 0.80, 3),
                  _candidate(0.70, 0.70, 4)]
    ranked = rank_candidates(candidates, "mixture_then_worst", 0.05)
    assert [candidate.frames for candidate in ranked] == [3, 2, 1, 4]
    assert ranked[0] is choose_candidate(candidates, "mixture_then_worst", 0.05)
    assert [candidate.frames for candidate in rank_candidates(candidates, "mixture")] == [2, 3, 1, 4]


def test_finalists_are_scored_again_and_chosen_on_pooled_scores(tmp_path) -> None:
    """The rule's first K checkpoints play fresh games; their records pool both scorings by game count, and
    the kept one is the rule's choice among the finalists on the pooled scores."""
    config = dataclasses.replace(_config(4), selection_finalists=2, selection_final_games=64)
    oracle, policy, selection = _robust_selection(config, tmp_path)
    records = selection["candidates"]
    firsts = [(c["first"] if c.get("finalist") else c, c["frames"]) for c in records]
    first = [_candidate(scores["win_rate"], scores["worst_win_rate"], frames) for scores, frames in firsts]
    expected = [c.frames for c in rank_candidates(first, "mixture_then_worst", 0.1)[:2]]
    finalists = [c for c in records if c.get("finalist")]
    assert sorted(c["frames"] for c in finalists) == sorted(expected)
    for record in finalists:
        for name, rate in record["opponents"].items():
            pooled = (32 * record["first"]["opponents"][name] + 64 * record["final"]["opponents"][name]) / 96
            assert rate == pytest.approx(pooled)
        assert record["worst_win_rate"] == min(record["opponents"].values())
    pooled = [_candidate(c["win_rate"], c["worst_win_rate"], c["frames"]) for c in finalists]
    assert selection["frames"] == choose_candidate(pooled, "mixture_then_worst", 0.1).frames
    judges = [make_policy(name, 32, None, seed) for name, seed in JUDGES]
    again = oracle._score(policy, Role.PURSUER, judges, [0.3, 0.7], 2 + FINALIST_SEED_OFFSET, 64)
    kept = next(c for c in finalists if c["frames"] == selection["frames"])
    assert again == kept["final"]  # the returned policy is the finalist it names


def test_bad_finalist_settings_are_refused() -> None:
    """Negative finalists or no final games: the errors name the fields."""
    with pytest.raises(ConfigError, match="selection_finalists"):
        dataclasses.replace(PPOConfig.cpu(), selection_finalists=-1)
    with pytest.raises(ConfigError, match="selection_final_games"):
        dataclasses.replace(PPOConfig.cpu(), selection_final_games=0)


def test_pooling_weighs_each_scoring_by_its_games() -> None:
    """Mixture scores pool directly; per-opponent scores pool per opponent, an opponent without games in
    one scoring takes the other's rate, and the mixture and worst are recomputed from the pooled rates."""
    pooled = PPOOracle._pool({"win_rate": 0.6}, {"win_rate": 0.9}, 100, 200, [1.0])
    assert pooled == {"win_rate": pytest.approx(0.8)}
    first = {"win_rate": 0.0, "opponents": {"a": 0.5, "b": float("nan")}}
    second = {"win_rate": 0.0, "opponents": {"a": 0.8, "b": 0.4}}
    pooled = PPOOracle._pool(first, second, 100, 300, [0.25, 0.75])
    assert pooled["opponents"] == {"a": pytest.approx(0.725), "b": pytest.approx(0.4)}
    assert pooled["win_rate"] == pytest.approx(0.25 * 0.725 + 0.75 * 0.4)
    assert pooled["worst_win_rate"] == pytest.approx(0.4)
