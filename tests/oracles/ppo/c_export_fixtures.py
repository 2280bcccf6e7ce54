"""Builders of the C-export tests: seeded actors with real normalizer statistics, recorded games."""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from skyduel.game import GameConfig, PursuitEvasionEnv
from skyduel.oracles import make_policy
from skyduel.oracles.ppo import ActorCritic, DeterministicActor, NeuralPolicy

HIDDEN = (128, 128)
"""The actor of the CPU preset (the issue's [128, 128] MLP)."""


@dataclasses.dataclass
class Recording:
    """Observations and states of both roles, one row per (step, game)."""

    obs: dict[str, np.ndarray]  # role -> (K, 24) what the env handed the policy
    state: dict[str, np.ndarray]  # role -> (K, 13) pos, quat (w, x, y, z), vel, omega after the step


def record_games(pursuer, evader, games: int, steps: int, seed: int) -> Recording:
    """Step ``games`` evaluation games ``steps`` times (games restart when they end); record every row."""
    env = PursuitEvasionEnv(games, GameConfig(), seed=seed, condition="evaluation")
    obs, _ = env.reset(seed=seed)
    index = np.arange(games)
    rows = {"obs": {"pursuer": [], "evader": []}, "state": {"pursuer": [], "evader": []}}
    for _ in range(steps):
        actions = {"pursuer": pursuer.act(obs["pursuer"], index), "evader": evader.act(obs["evader"], index)}
        obs, _, _, _, _ = env.step(actions)
        state = env.sim.state.to_numpy()
        stacked = np.concatenate([state.pos, state.quat, state.vel, state.omega], axis=1).astype(np.float32)
        for role, rows_of_role in (("pursuer", slice(0, games)), ("evader", slice(games, 2 * games))):
            rows["obs"][role].append(np.asarray(obs[role], dtype=np.float32))
            rows["state"][role].append(stacked[rows_of_role])
    return Recording({role: np.concatenate(values) for role, values in rows["obs"].items()},
                     {role: np.concatenate(values) for role, values in rows["state"].items()})


def handcrafted(games: int, seed: int) -> tuple:
    """FRPN pursuer and APF evader for ``games`` slots."""
    config = GameConfig()
    return (make_policy("frpn", num_envs=games, config=config, seed=seed),
            make_policy("apf", num_envs=games, config=config, seed=seed + 1))


def random_policy(role: str, seed: int, observations: np.ndarray) -> NeuralPolicy:
    """A ``NeuralPolicy`` with seeded random weights whose normalizer has absorbed ``observations``."""
    generator = torch.Generator().manual_seed(seed)
    model = ActorCritic(24, 4, HIDDEN, (8,))
    with torch.no_grad():
        for parameter in model.actor.parameters():
            parameter.copy_(torch.empty_like(parameter).uniform_(-1.0, 1.0, generator=generator)
                            / np.sqrt(max(parameter.shape[-1], 1)))
    model.normalizer.update(torch.from_numpy(observations))
    return NeuralPolicy(DeterministicActor(model), role, f"random-{role}-{seed}")


def _controller_gains(role: str) -> tuple[np.ndarray, np.ndarray]:
    """An affine chase (pursuer) or flee (evader) controller ``a = K obs + k0`` on the raw observation.

    Roll/pitch rates level the drone and tilt it towards (away from) the opponent; the thrust holds the
    opponent's height (the pursuer) or 1 m (the evader); yaw rate damps. Small-angle FLU geometry:
    roll phi ~ -R_12, pitch theta ~ R_02.
    """
    gain = np.zeros((4, 24))
    offset = np.zeros(4)
    sign = 1.0 if role == "pursuer" else -1.0
    attitude, damping = 0.6, 0.25  # [a per rad], [rad per m/s]
    lean = 0.29 if role == "pursuer" else 0.3  # [rad per m]
    # roll from R_12 (level), dp_y (lean), v_y (damp), omega_x; pitch likewise from R_02, dp_x, v_x, omega_y
    gain[0, [5, 19, 10, 12]] = attitude, -attitude * lean * sign, attitude * damping, -0.05
    gain[1, [2, 18, 9, 13]] = -attitude, attitude * lean * sign, -attitude * damping, -0.05
    gain[2, 14] = -0.05
    hover = -0.0362  # a_4 of hover on the Brushless (m g / T_max * 2 - 1)
    gain[3, 11] = -0.3
    if role == "pursuer":
        gain[3, 20], offset[3] = 0.3, hover  # climb to the opponent's height
    else:
        gain[3, 17], offset[3] = -0.3, hover + 0.3  # hold 1 m
        gain[0, 16], gain[1, 15] = attitude * 0.3, -attitude * 0.3  # lean back towards the arena centre
    return gain, offset


def controller_policy(role: str, seed: int, observations: np.ndarray) -> NeuralPolicy:
    """A ``NeuralPolicy`` that flies (an affine controller carried exactly by the ELU MLP) plus random units.

    Four units per hidden layer carry ``K obs + k0`` shifted by +2 into ELU's identity region; the other
    units are seeded random and reach the output with small weights, so the network is a plausible,
    non-trivial actor whose games end in captures, escapes and boundary violations.
    """
    policy = random_policy(role, seed, observations)
    actor = policy.actor
    first, second, last = (layer for layer in actor.actor if isinstance(layer, torch.nn.Linear))
    gain, offset = _controller_gains(role)
    mean = actor.normalizer.mean.numpy()
    scale = (actor.normalizer.var.sqrt() + actor.normalizer.eps).numpy()
    shift = 2.0
    with torch.no_grad():
        first.weight[:4] = torch.from_numpy(gain * scale[None, :]).float()
        first.bias[:4] = torch.from_numpy(gain @ mean + offset + shift).float()
        second.weight[:, :4] = 0.0
        second.weight[:4] = 0.0
        second.weight[:4, :4] = torch.eye(4)
        second.bias[:4] = 0.0
        last.weight.mul_(0.05)
        last.weight[:, :4] = torch.eye(4)
        last.bias.mul_(0.05)
        last.bias -= shift
    return policy
