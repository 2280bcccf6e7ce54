"""Rewards of eqs. (reward_p), (reward_e) and the shared regularizer, for batches of games.

    r_reg = -kappa_br ||omega_t||^2 - kappa_sm ||a^w_t - a^w_{t-1}|| - kappa_b b_t
    r_P   =  kappa_c delta_t beta_t + kappa_app (d_{t-1} - d_t) + r_reg_P
    r_E   =  kappa_s - kappa_c delta_t + r_reg_E
    beta_t = exp(-alpha_close max(0, v_close - v_safe)),  v_close = -u^T (v_E - v_P)

``u`` is the unit line of sight from the pursuer to the evader, so ``v_close > 0`` when they approach.
``a^w`` are the three body-rate components of the (clamped) action; ``a^w_{t-1}`` is zero at the first step
of an episode: the previous-action buffer is cleared at reset, as Isaac Lab (the paper's framework) does
in ``isaaclab/managers/action_manager.py`` (``ActionManager.reset`` sets ``_prev_action[env_ids] = 0``).
All functions take numpy arrays or torch tensors and return the same kind.
"""

from __future__ import annotations

from typing import Any

from skyduel.game import _arrays
from skyduel.game.config import GameConfig

__all__ = ["capture_factor", "closing_speed", "evader_reward", "pursuer_reward", "regularizer"]


def closing_speed(relative_position: Any, relative_velocity: Any, distance: Any) -> Any:
    """``v_close = -u^T dv`` ``(M,)`` with ``dp = p_E - p_P`` ``(M, 3)``, ``dv = v_E - v_P``, ``d = |dp|``."""
    along = (relative_position * relative_velocity).sum(1)
    return -along / distance.clip(min=1e-9)


def capture_factor(v_close: Any, config: GameConfig) -> Any:
    """``beta = exp(-alpha_close max(0, v_close - v_safe))`` ``(M,)``."""
    xp = _arrays.namespace(v_close)
    return xp.exp(-config.alpha_close * (v_close - config.v_safe).clip(min=0.0))


def regularizer(omega: Any, action_rates: Any, previous_action_rates: Any, out_of_bounds: Any,
                config: GameConfig) -> Any:
    """The shared regularizer ``r_reg`` ``(M,)`` of each drone: body rates, action change, own violation."""
    xp = _arrays.namespace(omega)
    change = action_rates - previous_action_rates
    violation = _arrays.as_float(out_of_bounds, omega)
    return (-config.kappa_br * (omega * omega).sum(1) - config.kappa_sm * xp.sqrt((change * change).sum(1))
            - config.kappa_b * violation)


def pursuer_reward(captured: Any, beta: Any, previous_distance: Any, distance: Any, reg: Any,
                   config: GameConfig) -> Any:
    """Eq. (reward_p) ``(M,)``: capture bonus scaled by ``beta``, approach term, regularizer.

    ``captured`` (M,) bool is ``delta_t``; ``out_of_bounds`` and ``captured`` may be bool arrays.
    """
    return config.kappa_c * (captured * beta) + config.kappa_app * (previous_distance - distance) + reg


def evader_reward(captured: Any, reg: Any, config: GameConfig) -> Any:
    """Eq. (reward_e) ``(M,)``: survival bonus, capture penalty, regularizer."""
    return config.kappa_s - config.kappa_c * _arrays.as_float(captured, reg) + reg
