"""A fast analytic stand-in for the quadrotor game, for testing the runner's mechanics in seconds.

Each policy is a skill and a style angle. The pursuer wins an episode with probability
``sigmoid(skill_p - skill_e + 1.5 cos(style_p - style_e))``: skill grows with training frames, and the
style term makes the game cyclic (the pursuer wants to match the evader's style, the evader to avoid it),
so opponent mixtures matter. Training warm-starts the skill and picks the best-response style on a grid.

The built-in oracle names (``ppo``, ``imitation:<teacher>``, ``frozen:<policy>``) all train that way; any
other registered oracle (a user's, a plugin's) is called like in the quadrotor world, with ``ToyStrategy``
opponents and warm start, and returns a ``ToyStrategy`` (or any object with ``skill`` and ``style``): the
toy world is where a plugin's wiring (entry points, ``plugins``, workers, Ray) is tested in seconds.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from skyduel.egta.oracle import BestResponseRequest, LoggingOracle
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.matchup import Matchup, matchup_rng
from skyduel.oracles.registry import OracleContext, make_oracle, oracle_entry
from skyduel.policy import Role
from skyduel.progress import progress_bar
from skyduel.runner.config import RunConfig
from skyduel.runner.members import Member
from skyduel.runner.world import Rollout

__all__ = ["BUILT_IN_ORACLES", "TOY_HANDCRAFTED", "ToyStrategy", "ToyWorld"]

# (skill, style) of the handcrafted members: weak, fixed strategies.
TOY_HANDCRAFTED: dict[str, tuple[float, float]] = {
    "hover": (-2.0, 0.0), "circle": (-1.5, 1.0), "lemniscate": (-1.2, 2.0), "trajectories": (-1.5, 1.0),
    "apf": (-0.5, 3.0), "mpc_evader": (0.0, 4.0), "frpn": (-0.5, 0.5), "mpc_pursuer": (0.0, 5.0),
    # The held-out pool (skyduel.oracles.heldout): evaluation-only opponents of other styles.
    "jink": (-0.8, 3.5), "sidestep": (-0.6, 4.5), "wall_runner": (-0.8, 5.5),
    "pure_pursuit_fast": (-1.0, 2.5),
    "intercept": (-0.3, 1.5),
}
_STYLE_WEIGHT = 1.5
_SKILL_PER_MILLION_FRAMES = 2.0
_STYLES = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
BUILT_IN_ORACLES = ("ppo", "imitation", "frozen")
"""Oracle names the toy world trains analytically; every other registered oracle is called."""


@dataclasses.dataclass(frozen=True)
class ToyStrategy:
    """A toy-world member as an oracle sees it: its name, role, skill and style angle."""

    name: str
    role: str
    skill: float
    style: float

    def policy(self, num_envs: int | None = None, seed: int | None = None) -> ToyStrategy:
        """The member itself (the toy game plays strategies, not observations)."""
        return self


def _sigmoid(x: np.ndarray) -> np.ndarray:
    """Logistic function."""
    return 1.0 / (1.0 + np.exp(-x))


class ToyWorld:
    """``World`` over the analytic toy game; checkpoints are ``policy.json`` files."""

    def __init__(self, config: RunConfig, members_root: Path, progress: bool = False) -> None:
        """Keep the config and where learned members live; ``progress`` shows each training's steps."""
        self.config = config
        self.members_root = Path(members_root)
        self.progress = progress

    def _parameters(self, member: Member) -> tuple[float, float]:
        """Return (skill, style) of a member."""
        if not member.learned:
            if member.name not in TOY_HANDCRAFTED:
                raise UnknownNameError(f"unknown policy {member.name!r}; known: {', '.join(TOY_HANDCRAFTED)}")
            return TOY_HANDCRAFTED[member.name]
        data = json.loads((self.members_root / member.role.value / member.name / "policy.json").read_text())
        return float(data["skill"]), float(data["style"])

    def strategy(self, member: Member) -> ToyStrategy:
        """``member`` as an oracle's opponent or warm start."""
        skill, style = self._parameters(member)
        return ToyStrategy(member.name, member.role.value, skill, style)

    def train(self, role: Role, opponents: Sequence[Member], probabilities: np.ndarray, frames: int,
              warm_start: Member | None, seed: int, folder: Path, oracle: str = "ppo") -> pd.DataFrame:
        """Grow the skill by the frame budget and choose the best-response style against the mixture
        (the built-in oracles, which have no toy teachers, all train so); call any other oracle."""
        entry, _ = oracle_entry(oracle)
        if entry.name not in BUILT_IN_ORACLES:
            request = BestResponseRequest(role.value, tuple(self.strategy(member) for member in opponents),
                                          np.asarray(probabilities, dtype=np.float64), frames,
                                          self.strategy(warm_start) if warm_start is not None else None,
                                          seed, folder, 0)
            return self._train_with(oracle, request)
        rng = np.random.default_rng(seed)
        skill = self._parameters(warm_start)[0] if warm_start is not None else 0.0
        opponent_skill = np.array([self._parameters(member)[0] for member in opponents])
        opponent_style = np.array([self._parameters(member)[1] for member in opponents])
        sign = 1.0 if role is Role.PURSUER else -1.0
        steps = 5
        rows = []
        bar = progress_bar(total=frames, unit="frame", unit_scale=True, desc=f"toy {role.value}",
                           disable=not self.progress)
        for step in range(1, steps + 1):
            current = skill + _SKILL_PER_MILLION_FRAMES * frames * step / steps / 1e6
            payoff = _sigmoid(sign * current - sign * opponent_skill[None, :]
                              + sign * _STYLE_WEIGHT * np.cos(_STYLES[:, None] - opponent_style[None, :]))
            expected = payoff @ np.asarray(probabilities)
            best = int(np.argmax(expected))
            rows.append({"frames": int(frames * step / steps), "episode/win_rate": float(expected[best]),
                         "episode/return": float(expected[best] + 0.01 * rng.standard_normal())})
            bar.set_postfix({"win": f"{expected[best]:.2f}"})
            bar.update(rows[-1]["frames"] - bar.n)
        bar.close()
        style = float(_STYLES[best] + 0.05 * rng.standard_normal())
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "policy.json").write_text(json.dumps({"skill": current, "style": style}))
        return pd.DataFrame(rows)

    def _train_with(self, oracle: str, request: BestResponseRequest) -> pd.DataFrame:
        """Run a registered (non-built-in) oracle and store the strategy it returns."""
        learner = make_oracle(oracle, OracleContext())
        result = request.call(learner)
        try:
            skill, style = float(result.skill), float(result.style)
        except (AttributeError, TypeError, ValueError) as error:
            raise ConfigError(f"oracle {oracle!r} returned {type(result).__name__}; in the toy world an "
                              "oracle returns a ToyStrategy (skill, style)") from error
        folder = Path(request.folder)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "policy.json").write_text(json.dumps({"skill": skill, "style": style}))
        rows = learner.log if isinstance(learner, LoggingOracle) and learner.log else []
        return pd.DataFrame(rows or [{"frames": int(request.budget or 0)}])

    def evaluate(self, pairs: Sequence[tuple[Member, Member]], episodes: int, condition: str,
                 seed: int) -> pd.DataFrame:
        """Draw outcome counts of each pair from its own seeded generator."""
        rows = []
        for pursuer, evader in pairs:
            skill_p, style_p = self._parameters(pursuer)
            skill_e, style_e = self._parameters(evader)
            probability = float(_sigmoid(np.array(skill_p - skill_e
                                                  + _STYLE_WEIGHT * np.cos(style_p - style_e))))
            rng = matchup_rng(seed, Matchup(pursuer.name, evader.name, episodes))  # the engine's seeding
            wins = int(rng.binomial(episodes, probability))
            capture, evader_oob = rng.multinomial(wins, [0.9, 0.1])
            escape, pursuer_oob = rng.multinomial(episodes - wins, [0.8, 0.2])
            rows.append({"pursuer": pursuer.name, "evader": evader.name, "condition": condition,
                         "capture": int(capture), "escape": int(escape), "pursuer_oob": int(pursuer_oob),
                         "evader_oob": int(evader_oob), "episodes": int(episodes)})
        return pd.DataFrame(rows)

    def rollouts(self, pursuer: Member, evader: Member, count: int, seed: int) -> list[Rollout]:
        """Synthetic top-view engagements: the pursuer closes in at a skill-dependent speed."""
        rng = np.random.default_rng(seed)
        skill_p = self._parameters(pursuer)[0]
        skill_e = self._parameters(evader)[0]
        result = []
        for _ in range(count):
            steps = 100
            time = np.linspace(0.0, 4.0, steps)
            phase = rng.uniform(0, 2 * np.pi)
            evader_path = np.stack([np.cos(time + phase), 1.5 * np.sin(time + phase), np.ones(steps)], 1)
            start = np.array([0.0, -1.5, 1.0])
            blend = np.clip(time[:, None] * _sigmoid(np.array(skill_p - skill_e)) / 2.0, 0.0, 1.0)
            pursuer_path = (1 - blend) * start + blend * evader_path
            gap = np.linalg.norm(pursuer_path[-1] - evader_path[-1])
            result.append({"pursuer": pursuer_path, "evader": evader_path, "outcome": 1 if gap < 0.1 else 2,
                           "pursuer_name": pursuer.name, "evader_name": evader.name})
        return result
