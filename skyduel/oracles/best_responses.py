"""The built-in oracles a population run chooses by name per role (``skyduel.oracles.make_oracle``).

- ``ppo``: a PPO best response against the mixture (``PPOOracle``), warm-started from the role's previous
  member's full agent (networks, normalizer, optimizer: the paper's choice).
- ``imitation:<teacher>``: the first member clones the handcrafted ``teacher`` by DAgger against the
  mixture (``ImitationOracle``), then fine-tunes it with PPO and keeps the checkpoint that wins most
  against the mixture, the clone included; every later member is PPO from the previous one. Every PPO
  update is kickstarted by the teacher when ``imitation.kickstart_steps`` > 0 (Schmitt et al. 2018), in
  every member (``kickstart_members = "all"``) or in the clone's fine-tuning only (``"first"``).
- With ``ppo.retention_coef`` > 0, a warm-started PPO best response of either oracle is pulled toward
  its predecessor's actions on the games against the opponents the predecessor trained against with a
  positive weight (``skyduel.oracles.ppo.retention``; ``stored.retained_opponents`` reads them from its
  ``member.json``); where none of those is in the new mixture (AMSDRL's latest-opponent mode), nothing is
  retained.
- ``frozen:<policy>``: the registered handcrafted ``policy`` itself, whatever the mixture (a fixed
  member; for baselines and for a population that should not learn).

Each implements the ``skyduel.egta.Oracle`` protocol and keeps the rows of its last training log in
``log``. Opponents and warm starts are ``skyduel.oracles.stored.StoredMember`` objects or plain policies.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from skyduel.errors import ConfigError
from skyduel.oracles.registry import OracleContext, make_policy, policy_entry, register_oracle
from skyduel.oracles.stored import retained_opponents, write_handcrafted
from skyduel.oracles.warm_start import ppo_warm_start
from skyduel.policy import Policy, Role, as_policy

__all__ = ["FrozenOracle", "ImitationThenPPO", "PPOBestResponse"]


def _ppo_config(context: OracleContext) -> Any:
    """The context's PPO settings (the ``cpu`` preset when it has none)."""
    from skyduel.oracles.ppo_config import PPOConfig

    return context.ppo if context.ppo is not None else PPOConfig.cpu()


class PPOBestResponse:
    """``ppo``: PPO against the mixture, warm-started from the previous member's full agent."""

    def __init__(self, context: OracleContext) -> None:
        """Keep the run's game and PPO settings."""
        self.context = context
        self.ppo = _ppo_config(context)
        self.log: list[dict[str, float]] = []

    def _train(self, role: Role, opponents: Sequence[Any], mixture: np.ndarray, budget: int | None,
               start: Any, seed: int, folder: Path | None, *, mode: str | None = None,
               select_start: bool = False, kickstart: Any | None = None,
               retain: Sequence[int] | None = ()) -> Policy:
        """One PPO run from ``start`` (a checkpoint path or dict, or None) against the mixture."""
        from skyduel.oracles.ppo import PPOOracle

        learner = PPOOracle(self.ppo, self.context.game, progress=self.context.progress, tensorboard=False)
        policies = [as_policy(member, self.ppo.num_envs, seed + index)
                    for index, member in enumerate(opponents)]
        judges = None
        if self.ppo.selection_points > 0:  # separate instances: stateful opponents keep per-slot state
            judges = [as_policy(member, self.ppo.selection_games, seed + index)
                      for index, member in enumerate(opponents)]
        policy = learner.train(role, policies, [float(p) for p in mixture], frames=budget,
                                       warm_start=start, seed=seed, log_dir=folder,
                                       name=folder.name if folder is not None else None, warm_start_mode=mode,
                                       selection_opponents=judges, select_start=select_start,
                                       kickstart=kickstart, retain=retain)
        self.log = list(learner.last_trainer.history) if learner.last_trainer is not None else []
        return policy

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> Policy:
        """Train a PPO best response; with ``folder``: policy.pt, policy.onnx and train_log.csv there."""
        return self._train(Role(role), opponents, mixture, budget, ppo_warm_start(warm_start), seed, folder,
                           retain=retained_opponents(warm_start, opponents))


_checkpoint = ppo_warm_start  # the earlier private name


class ImitationThenPPO(PPOBestResponse):
    """``imitation:<teacher>``: DAgger of the teacher for the first member, PPO (kickstarted) after."""

    def __init__(self, teacher: str, context: OracleContext) -> None:
        """Clone the registered handcrafted ``teacher``."""
        super().__init__(context)
        policy_entry(teacher)  # unknown teachers fail here, naming the known policies
        self.teacher = teacher
        from skyduel.oracles.imitation_config import ImitationConfig

        self.imitation = context.imitation if context.imitation is not None else ImitationConfig()

    def _kickstart(self, seed: int) -> Any | None:
        """The teacher distillation after every PPO update (None when ``kickstart_steps`` is 0)."""
        if self.imitation.kickstart_steps == 0:
            return None
        from skyduel.oracles.ppo.kickstart import Kickstart

        teacher = make_policy(self.teacher, self.ppo.num_envs, self.context.game, seed)
        return Kickstart(teacher, self.imitation.kickstart_steps,
                         learning_rate=self.imitation.kickstart_learning_rate)

    def _clone(self, role: Role, opponents: Sequence[Any], mixture: np.ndarray, seed: int,
               folder: Path | None) -> dict[str, Any]:
        """DAgger of the teacher against the mixture; return the checkpoint PPO starts from."""
        import pandas as pd

        from skyduel.io import atomic_write_with
        from skyduel.oracles.imitation import ImitationOracle

        policies = [as_policy(member, self.imitation.num_envs, seed + index)
                    for index, member in enumerate(opponents)]
        oracle = ImitationOracle(self.teacher, self.imitation, self.ppo, self.context.game)
        _, payload = oracle.train(role, policies, [float(p) for p in mixture], seed=seed,
                                          name=folder.name if folder is not None else None)
        if folder is not None:
            frame = pd.DataFrame(oracle.history)
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_with(folder / "imitation_log.csv", lambda path: frame.to_csv(path, index=False))
        return payload

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> Policy:
        """Clone then fine-tune (first member), or continue the previous member with PPO."""
        role = Role(role)
        if warm_start is None:
            start = self._clone(role, opponents, mixture, seed, folder)
            return self._train(role, opponents, mixture, budget, start, seed, folder, mode="policy",
                               select_start=True, kickstart=self._kickstart(seed))
        kickstart = self._kickstart(seed) if self.imitation.kickstart_members == "all" else None
        return self._train(role, opponents, mixture, budget, ppo_warm_start(warm_start), seed, folder,
                           kickstart=kickstart, retain=retained_opponents(warm_start, opponents))


class FrozenOracle:
    """``frozen:<policy>``: the handcrafted policy itself, whatever the mixture."""

    def __init__(self, policy_name: str, context: OracleContext) -> None:
        """Answer with the registered policy ``policy_name``."""
        self.entry = policy_entry(policy_name)
        self.context = context
        self.log: list[dict[str, float]] = []

    def best_response(self, role: str, opponents: Sequence[Any], mixture: np.ndarray, *,
                      budget: int | None = None, warm_start: Any | None = None, seed: int = 0,
                      folder: Path | None = None, generation: int = 0) -> Policy:
        """Return the fixed policy (with ``folder``: ``handcrafted.json`` names it there)."""
        if Role(role) is not Role(self.entry.role):
            raise ConfigError(f"oracle frozen:{self.entry.name}: {self.entry.name!r} plays the "
                              f"{Role(self.entry.role).value}, not the {Role(role).value}")
        if folder is not None:
            write_handcrafted(folder, self.entry.name)
        self.log = [{"frames": 0}]
        return make_policy(self.entry.name, None, self.context.game, seed)


@register_oracle("ppo", "PPO best response, warm-started from the previous member (paper)")
def _ppo(argument: str | None, context: OracleContext) -> PPOBestResponse:
    return PPOBestResponse(context)


@register_oracle("imitation", "DAgger clone of a handcrafted teacher, then PPO kickstarted by it",
                 argument="teacher")
def _imitation(argument: str | None, context: OracleContext) -> ImitationThenPPO:
    return ImitationThenPPO(str(argument), context)


@register_oracle("frozen", "a handcrafted policy as a fixed member", argument="policy")
def _frozen(argument: str | None, context: OracleContext) -> FrozenOracle:
    return FrozenOracle(str(argument), context)
