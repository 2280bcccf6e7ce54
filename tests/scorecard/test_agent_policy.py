"""A run's deployable agent folder as a policy: scorecard, evaluate, replay and fly all accept it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from skyduel.errors import ConfigError
from skyduel.oracles.mixture_policy import MixturePolicy, load_agent_policy
from skyduel.scorecard import scorecard

STORED_PURSUER = Path(__file__).parents[1] / "hardware" / "data" / "quick_pursuer.pt"


def _agent(root: Path) -> Path:
    """RUN/agents/pursuer mixing a learned member (a stored quick-default pursuer) and FRPN half and half."""
    member = root / "members" / "pursuer" / "P-gen02"
    member.mkdir(parents=True)
    shutil.copy(STORED_PURSUER, member / "policy.pt")
    folder = root / "agents" / "pursuer"
    folder.mkdir(parents=True)
    record = {"role": "pursuer", "members": ["frpn", "P-gen02"], "probabilities": [0.5, 0.5],
              "best_member": "frpn", "label": "pursuer-agent",
              "member_folders": {"frpn": None, "P-gen02": "../../members/pursuer/P-gen02"}}
    (folder / "agent.json").write_text(json.dumps(record))
    return folder


def test_the_agent_plays_between_its_members_on_the_same_games(tmp_path) -> None:
    """Against the jink evader (128 games each): FRPN wins ~0.95 and the stored learned pursuer ~0.3; the
    mixture, one member per game, lands between them (margin 0.12, ~4 sd of a 64-game half)."""
    folder = _agent(tmp_path)
    card = scorecard(folder, "pursuer", episodes=128, pool=["jink"], references=["frpn"])
    learned = scorecard(tmp_path / "members" / "pursuer" / "P-gen02", "pursuer", episodes=128, pool=["jink"],
                        references=[])
    rates = card.results.set_index("policy")["win_rate"]
    agent, frpn = float(rates["pursuer-agent"]), float(rates["frpn"])
    alone = float(learned.results["win_rate"].iloc[0])
    low, high = sorted((frpn, alone))
    assert low - 0.12 <= agent <= high + 0.12
    assert abs(agent - (frpn + alone) / 2) <= 0.12
    best = scorecard(folder, "pursuer", episodes=32, pool=["hover"], references=[], agent_rule="best_member")
    assert best.subject == "frpn"


def test_the_other_verbs_load_agent_folders(tmp_path) -> None:
    """evaluate's and fly's policy loaders and replay's ``agent`` name resolve the agent folder."""
    from skyduel.cli.evaluate import load_any_policy
    from skyduel.hardware.session import resolve_policy
    from skyduel.policy import Role
    from skyduel.replay import run_member

    folder = _agent(tmp_path)
    assert isinstance(load_any_policy(str(folder), Role.PURSUER, 8, None, 0), MixturePolicy)
    assert isinstance(resolve_policy(str(folder), "pursuer"), MixturePolicy)
    with pytest.raises(ConfigError, match="not the evader"):
        resolve_policy(str(folder), "evader")
    assert run_member(tmp_path, "agent", "pursuer") == str(folder)
    with pytest.raises(ConfigError, match="no deployable evader agent"):
        run_member(tmp_path, "agent", "evader")
    with pytest.raises(ConfigError, match="unknown agent rule"):
        load_agent_policy(folder, 4, rule="average")
