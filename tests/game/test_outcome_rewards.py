"""Outcome win definitions and the reward terms of eqs. (reward_p), (reward_e)."""

from __future__ import annotations

import math

import numpy as np
import torch

from skyduel.game import (
    GameConfig,
    Outcome,
    capture_factor,
    closing_speed,
    evader_reward,
    evader_wins,
    pursuer_reward,
    pursuer_wins,
    regularizer,
    wins,
)


def test_every_finished_outcome_is_won_by_exactly_one_side() -> None:
    finished = np.array([Outcome.CAPTURE, Outcome.ESCAPE, Outcome.PURSUER_OOB, Outcome.EVADER_OOB])
    np.testing.assert_array_equal(pursuer_wins(finished), [True, False, False, True])
    np.testing.assert_array_equal(evader_wins(finished), pursuer_wins(finished) == False)  # noqa: E712
    assert pursuer_wins(Outcome.CAPTURE) and not pursuer_wins(int(Outcome.ESCAPE))
    assert wins(Outcome.PURSUER_OOB, "evader") and not wins(Outcome.PURSUER_OOB, "pursuer")
    assert not pursuer_wins(Outcome.RUNNING) and not evader_wins(Outcome.RUNNING)
    assert torch.equal(pursuer_wins(torch.tensor([1, 2, 3, 4])), torch.tensor([True, False, False, True]))


def test_the_outcome_scheme_is_the_win_rule() -> None:
    from skyduel.game import OUTCOME_NAMES, PURSUIT_EVASION

    assert PURSUIT_EVASION.outcomes == ("capture", "escape", "pursuer_oob", "evader_oob")
    for code, name in OUTCOME_NAMES.items():
        assert int(Outcome[name.upper()]) == code
        for role in ("pursuer", "evader"):
            assert (name in PURSUIT_EVASION.wins_for(role)) == wins(code, role), (name, role)


def test_closing_speed_and_capture_factor() -> None:
    config = GameConfig()
    dp = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]], np.float32)  # p_E - p_P
    dv = np.array([[-3.0, 5.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], np.float32)  # v_E - v_P
    v_close = closing_speed(dp, dv, np.linalg.norm(dp, axis=1))
    np.testing.assert_allclose(v_close, [3.0, -1.0, 1.0])
    beta = capture_factor(v_close, config)
    np.testing.assert_allclose(beta, [math.exp(-3.0 * 1.0), 1.0, 1.0], rtol=1e-6)
    assert beta.dtype == np.float32


def test_rewards_follow_the_equations() -> None:
    config = GameConfig()
    omega = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]], np.float32)
    rates = np.array([[0.5, 0.0, 0.0], [0.3, 0.4, 0.0]], np.float32)
    previous = np.zeros((2, 3), np.float32)
    out = np.array([False, True])
    reg = regularizer(omega, rates, previous, out, config)
    np.testing.assert_allclose(reg, [-0.001 * 9 - 0.002 * 0.5, -0.002 * 0.5 - 10.0], rtol=1e-6)
    captured = np.array([True, False])
    beta = np.array([0.5, 1.0], np.float32)
    r_p = pursuer_reward(captured, beta, np.array([0.3, 1.0], np.float32), np.array([0.1, 1.2], np.float32),
                         reg, config)
    np.testing.assert_allclose(r_p, [10 * 0.5 + 0.25 * 0.2 + reg[0], 0.25 * -0.2 + reg[1]], rtol=1e-5)
    r_e = evader_reward(captured, reg, config)
    np.testing.assert_allclose(r_e, [0.0025 - 10 + reg[0], 0.0025 + reg[1]], rtol=1e-6)
    assert r_p.dtype == np.float32 and r_e.dtype == np.float32 and reg.dtype == np.float32
