"""What a run report needs to know about a run besides its empirical game: ``RunSummary``.

The report reads an ``EmpiricalGame`` (the final-evaluation outcome counts) and this summary; it does not
know where either came from. ``skyduel.runner.summary.load_run_summary`` builds one from a run directory;
a script can build one by hand (say for a population trained elsewhere).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

__all__ = ["RunMember", "RunSummary"]


@dataclasses.dataclass(frozen=True)
class RunMember:
    """One member of a run's populations."""

    name: str
    role: str  # "pursuer" or "evader"
    generation: int  # the generation that trained it (0: pretraining); ignored for handcrafted members
    kind: str = "learned"  # "learned" or "handcrafted"
    folder: Path | None = None  # a learned member's checkpoint folder (what ``skyduel scorecard`` loads)

    @property
    def learned(self) -> bool:
        """True for a trained member."""
        return self.kind == "learned"


@dataclasses.dataclass(frozen=True, eq=False)
class RunSummary:
    """A run's settings, members, mixtures, training logs, progress and recorded engagements."""

    name: str
    """The run's name (its directory), used in messages."""
    method: str
    seed: int
    generations: int
    """Generations after pretraining that the run is configured for."""
    members: tuple[RunMember, ...]
    meta_solver: str = ""
    meta_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    opponents: str = ""
    """Which opponents each oracle trains against (``population`` or ``latest``)."""
    frames_per_oracle: int = 0
    num_envs: int = 0
    role_num_envs: Mapping[str, int] = dataclasses.field(default_factory=dict)
    """A role's own PPO game count where it differs from ``num_envs`` (``oracles.<role>_num_envs``)."""
    world: str = ""
    mixtures: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    """Columns ``generation, role, opponent, probability, win_rate, episodes``: each training mixture."""
    training_logs: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    """Every learned member's training log stacked, with ``role`` and ``generation`` columns."""
    completed: tuple[str, ...] = ()
    """The run's completed steps in order (``gen01/pursuer/train``, ..., ``final/evaluate``)."""
    step_seconds: Mapping[str, float] = dataclasses.field(default_factory=dict)
    wall_seconds: float = 0.0
    finished: bool = False
    """True once the final evaluation is recorded."""
    resume_command: str = ""
    """The command that continues an unfinished run."""
    game_config: Any | None = None
    """The run's ``GameConfig`` (arena and time step for figures and replays, scorecard games)."""
    rollouts: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    """Recorded representative engagements (``skyduel.runner.rollouts`` columns); empty if none."""
    rollouts_time: float = 0.0
    """When ``rollouts`` was recorded (a POSIX time): replays drawn before it are drawn again."""
    agents: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Each role's deployable agent (``skyduel.egta.deployable.DeployableAgent``), once the run wrote it."""
    hardened: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Each role's hardened agent record (``RUN/agents/<role>-hardened/agent.json``), where ``skyduel
    harden`` wrote one."""
    selections: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    """Each learned member's checkpoint-selection record by name (``policy.pt`` metadata ``selection``:
    the kept checkpoint's ``frames`` and every scored checkpoint's ``candidates``); empty if none.
    ``skyduel.runner.summary.write_run_report`` fills it (``load_selection_records``)."""

    @property
    def learned_generations(self) -> dict[str, int]:
        """Generation of each learned member, by name."""
        return {member.name: member.generation for member in self.members if member.learned}

    def final_member(self, role: str) -> RunMember | None:
        """The newest learned member of ``role``, None before the first one is trained."""
        learned = [member for member in self.members if member.learned and member.role == role]
        return max(learned, key=lambda member: member.generation) if learned else None
