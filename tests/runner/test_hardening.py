"""Hardening a finished run's agents (skyduel.runner.hardening, ``skyduel harden``) on the toy world:
plumbing, caching and what must stay untouched; the algorithm's guarantees are tested on matrix games
(tests/egta/test_hardening.py)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from skyduel.errors import ConfigError
from skyduel.policy import Role
from skyduel.runner import start_run
from skyduel.runner.agents import agent_folder, read_agents
from skyduel.runner.hardening import (
    HardeningRequest,
    exploiter_name,
    harden_run,
    hardened_agent_folder,
    read_hardening,
)
from tests.runner.conftest import build_toy_config

FRAMES = 200_000


@pytest.fixture
def finished_run(tmp_path):
    """A finished one-generation toy run."""
    return start_run(build_toy_config("amspbh", generations=1), tmp_path / "run", report=False).root


def test_hardening_writes_new_agents_and_leaves_the_run_untouched(finished_run) -> None:
    """Two rounds for both roles: each round's exploiter is scored against every member of the agent's
    population, the hardened agents keep that population (the exploiters are opponents only) and the
    run's own agents, populations and member folders are byte for byte what they were."""
    before = {role: (agent_folder(finished_run, role) / "agent.json").read_bytes() for role in ("pursuer",
                                                                                             "evader")}
    members_before = sorted(p.name for p in (finished_run / "members" / "evader").iterdir())
    states = harden_run(finished_run, HardeningRequest(2, FRAMES, 64))
    agents = read_agents(finished_run)
    for role in (Role.PURSUER, Role.EVADER):
        state = states[role]
        assert [r.exploiter for r in state.rounds] == [exploiter_name(role, 1), exploiter_name(role, 2)]
        assert state.members == agents[role].members
        assert state.all_opponents()[-2:] == (exploiter_name(role, 1), exploiter_name(role, 2))
        record = json.loads((hardened_agent_folder(finished_run, role) / "agent.json").read_text())
        assert record["members"] == list(agents[role].members)
        assert sum(record["probabilities"]) == pytest.approx(1.0)
        assert record["label"] == f"{role.value}-hardened" and len(record["hardening"]["rounds"]) == 2
        assert (agent_folder(finished_run, role) / "agent.json").read_bytes() == before[role.value]
    assert sorted(p.name for p in (finished_run / "members" / "evader").iterdir()) == members_before
    rounds = pd.read_csv(finished_run / "hardening" / str(FRAMES) / "rounds.csv")
    assert len(rounds) == 2 * sum(len(agents[role].members) for role in agents)
    assert (rounds["games"] == 64).all()
    read_back = read_hardening(finished_run, FRAMES)[Role.PURSUER]
    assert read_back.exploitability_by_round() == states[Role.PURSUER].exploitability_by_round()
    assert (read_back.table() == states[Role.PURSUER].table()).all()


def test_hardening_resumes_adds_rounds_and_refuses_another_request(finished_run, monkeypatch) -> None:
    """A second call with the same rounds trains and plays nothing; one more round trains one exploiter
    per role; other games per member in the same folder are refused."""
    import skyduel.runner.hardening as hardening

    harden_run(finished_run, HardeningRequest(1, FRAMES, 64, ("pursuer",)))
    trained = []
    real = hardening.train_all
    monkeypatch.setattr(hardening, "train_all", lambda world, requests: trained.append(len(requests)) or
                        real(world, requests))
    again = harden_run(finished_run, HardeningRequest(1, FRAMES, 64, ("pursuer",)))
    assert trained == [] and len(again[Role.PURSUER].rounds) == 1
    more = harden_run(finished_run, HardeningRequest(2, FRAMES, 64, ("pursuer",)))
    assert trained == [1] and len(more[Role.PURSUER].rounds) == 2
    with pytest.raises(ConfigError, match="games differ"):
        harden_run(finished_run, HardeningRequest(2, FRAMES, 32, ("pursuer",)))


def test_a_tolerance_changes_the_written_agent_never_the_exploiters_target(finished_run, monkeypatch) -> None:
    """With a tolerance, round 2's exploiter still trains against the exact maximin after round 1, and the
    written agent is the maximum-entropy one within the tolerance. On cached rounds another tolerance
    trains nothing (it is not part of the cache's manifest) and rewrites the agent."""
    import dataclasses

    import skyduel.runner.hardening as hardening

    request = HardeningRequest(2, FRAMES, 64, ("pursuer",), tolerance=0.2)
    state = harden_run(finished_run, request)[Role.PURSUER]
    after_round_one = dataclasses.replace(state, rounds=state.rounds[:1])
    assert state.rounds[1].mixture.tolist() == pytest.approx(after_round_one.mixture().tolist())
    path = hardened_agent_folder(finished_run, "pursuer") / "agent.json"
    record = json.loads(path.read_text())
    mixture, value, worst = state.agent(0.2)
    assert record["tolerance"] == 0.2 and record["probabilities"] == pytest.approx(list(mixture))
    assert (record["value"], record["worst_opponent"]) == (pytest.approx(value), worst)
    assert record["value"] >= state.value()[0] - 0.2 - 1e-9
    monkeypatch.setattr(hardening, "train_all", lambda world, requests: pytest.fail("trained again"))
    harden_run(finished_run, HardeningRequest(2, FRAMES, 64, ("pursuer",)))
    exact = json.loads(path.read_text())
    assert exact["tolerance"] == 0.0 and exact["probabilities"] == pytest.approx(state.mixture().tolist())
    with pytest.raises(ConfigError, match="agent-tolerance"):
        HardeningRequest(1, FRAMES, 64, tolerance=1.0)


def test_bad_requests_and_unfinished_runs_are_refused(tmp_path) -> None:
    """Rounds, frames, games and roles are checked; a run without agents says to finish it."""
    for changes, message in (({"rounds": 0}, "rounds"), ({"frames": 0}, "frames"), ({"games": 0}, "games"),
                             ({"roles": ("hunter",)}, "role")):
        with pytest.raises(ConfigError, match=message):
            HardeningRequest(**{"rounds": 1, "frames": 10, "games": 10, **changes})
    with pytest.raises(ConfigError, match=r"config\.toml"):
        harden_run(tmp_path, HardeningRequest(1, FRAMES, 8))


def test_the_harden_verb_then_exploit_on_the_hardened_agent(finished_run, capsys) -> None:
    """``skyduel harden RUN --role pursuer`` prints each round's exploitability and the hardened agent;
    ``skyduel exploit RUN/agents/pursuer-hardened`` caches under its own label, beside the run agent's."""
    from skyduel.cli import main

    assert main(["harden", str(finished_run), "--role", "pursuer", "--rounds", "1", "--frames", str(FRAMES),
                 "--games", "32", "--workers", "1"]) == 0
    printed = capsys.readouterr()
    assert "round 1" in printed.out and "pursuer-hardened" in printed.out
    assert f"skyduel exploit {hardened_agent_folder(finished_run, 'pursuer')}" in printed.err
    assert main(["harden", str(finished_run), "--role", "evader", "--rounds", "1", "--frames", str(FRAMES),
                 "--games", "32", "--workers", "1"]) == 0
    hint = capsys.readouterr().err  # the hint names the role's own hardened agent
    assert f"skyduel exploit {hardened_agent_folder(finished_run, 'evader')}" in hint
    assert "pursuer" not in hint
    assert main(["exploit", str(hardened_agent_folder(finished_run, "pursuer")), "--frames", str(FRAMES),
                 "--seeds", "0", "--games", "32", "--no-reference", "--workers", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["target"]["target"] == "pursuer-hardened"
    assert (finished_run / "exploit" / f"pursuer-hardened-{FRAMES}" / "target" / "scores.csv").is_file()
    assert main(["harden", str(finished_run / "nowhere")]) == 2


def test_an_agent_naming_a_held_out_policy_is_refused(finished_run) -> None:
    """Hardening trains exploiters against the agent's members and chooses on its opponents: a record that
    names a held-out policy in either (hand-edited) stops it before anything trains."""
    path = agent_folder(finished_run, "pursuer") / "agent.json"
    record = json.loads(path.read_text())
    record["opponents"] = [*record["opponents"], "wall_runner"]
    path.write_text(json.dumps(record))
    with pytest.raises(ConfigError, match="wall_runner"):
        harden_run(finished_run, HardeningRequest(1, FRAMES, 8, ("pursuer",)))
    assert not (finished_run / "hardening").exists()


def test_the_report_shows_the_hardened_agents(finished_run) -> None:
    """After ``harden_run`` the run's report has a "Hardened agents" section with each round's exploiter and
    a table of the hardened agent against the final evaluation's opponents."""
    from skyduel.runner.summary import write_run_report

    harden_run(finished_run, HardeningRequest(1, FRAMES, 32, ("pursuer",)))
    text = write_run_report(finished_run, replays=False).read_text()
    section = text.split("## Hardened agents", 1)[1].split("\n## ", 1)[0]
    assert "Hardened pursuer" in section and "H-pursuer-round1 won" in section
    assert (finished_run / "report" / "tables" / "agent_pursuer_hardened.csv").is_file()
    verdict = text.split("## Verdict", 1)[1].split("\n## ", 1)[0]
    assert "Hardened pursuer" in verdict and "hardening rounds" in verdict


def test_a_run_with_hardening_rounds_ends_with_hardened_agents(tmp_path) -> None:
    """``[evaluation] hardening_rounds = 1``: the run hardens both agents after writing them (one exploiter
    per role, the run's frames per oracle and final-evaluation games) and records the step; a bad role
    list is refused with its key."""
    import dataclasses

    from skyduel.runner.config import EvaluationConfig

    base = build_toy_config("amspbh", generations=1)
    config = dataclasses.replace(base, evaluation=dataclasses.replace(base.evaluation, hardening_rounds=1))
    directory = start_run(config, tmp_path / "run", report=False)
    assert directory.progress.done("final/harden")
    for role in ("pursuer", "evader"):
        record = json.loads((hardened_agent_folder(directory.root, role) / "agent.json").read_text())
        assert record["hardening"]["frames"] == base.frames_per_oracle
        assert [entry["exploiter"] for entry in record["hardening"]["rounds"]] == [exploiter_name(role, 1)]
    rounds = pd.read_csv(directory.root / "hardening" / str(base.frames_per_oracle) / "rounds.csv")
    assert (rounds["games"] == base.evaluation.final_episodes).all()
    with pytest.raises(ConfigError, match=r"evaluation\.hardening_roles"):
        EvaluationConfig(hardening_roles=("pursuer", "pursuer"))


def test_the_hardening_world_keeps_the_run_worlds_executor(finished_run) -> None:
    """In a run on workers, hardening trains on the same executor, resolving members under its own folder;
    a world without executors falls back to the config's world in this process."""
    from skyduel.distributed.executor_world import ExecutorWorld
    from skyduel.egta.executor import LocalExecutor
    from skyduel.runner.hardening import hardening_world
    from skyduel.runner.toy import ToyWorld

    config = build_toy_config("amspbh", generations=1)
    executor = LocalExecutor()
    world = ExecutorWorld(config, finished_run / "members", executor, chunk_size=2, shared_filesystem=True)
    rerooted = hardening_world(world, config, finished_run, FRAMES)
    assert isinstance(rerooted, ExecutorWorld) and rerooted.executor is executor
    assert rerooted.members_root == finished_run / "hardening" / str(FRAMES) / "members"
    assert rerooted.chunk_size == 2 and rerooted.shared_filesystem
    assert isinstance(hardening_world(None, config, finished_run, FRAMES), ToyWorld)


def test_skyduel_run_with_hardening_names_the_hardened_agent(tmp_path, capsys) -> None:
    """``skyduel run`` of a config with ``hardening_rounds = 1`` (pursuer only) closes with the hardened
    pursuer agent's mixture, its round's exploitability and its folder; the evader is not hardened."""
    import dataclasses

    from skyduel.cli import main

    base = build_toy_config("amspbh", generations=1)
    config = dataclasses.replace(base, evaluation=dataclasses.replace(base.evaluation, hardening_rounds=1,
                                                                      hardening_roles=("pursuer",)))
    path = tmp_path / "hardened.toml"
    path.write_text(config.to_toml())
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--quiet", "--no-report"]) == 0
    printed = capsys.readouterr().out
    assert "hardened pursuer agent:" in printed and "pursuer-hardened" in printed
    assert "hardened evader" not in printed
    assert not hardened_agent_folder(tmp_path / "run", "evader").exists()


def test_two_exploiters_per_round_train_at_once_and_the_first_is_the_one_exploiter_rounds(
        finished_run, tmp_path, monkeypatch) -> None:
    """``exploiters=2``: one ``train_all`` call trains both exploiters of the round; both are scored and
    join the opponents; the first is the one-exploiter hardening's (same seed, same wins on a copy of the
    run); a cache made with another count is refused, naming the setting."""
    import shutil

    import skyduel.runner.hardening as hardening

    copy = tmp_path / "copy"
    shutil.copytree(finished_run, copy)
    trained = []
    real = hardening.train_all
    monkeypatch.setattr(hardening, "train_all", lambda world, requests: trained.append(len(requests)) or
                        real(world, requests))
    two = harden_run(finished_run, HardeningRequest(1, FRAMES, 64, ("pursuer",), exploiters=2))[Role.PURSUER]
    one = harden_run(copy, HardeningRequest(1, FRAMES, 64, ("pursuer",)))[Role.PURSUER]
    assert trained == [2, 1]
    assert [r.exploiter for r in two.rounds] == [exploiter_name(Role.PURSUER, 1),
                                                 exploiter_name(Role.PURSUER, 1, 1)]
    assert (two.rounds[0].wins == one.rounds[0].wins).all()
    assert read_hardening(finished_run, FRAMES)[Role.PURSUER].all_opponents() == two.all_opponents()
    record = json.loads((hardened_agent_folder(finished_run, Role.PURSUER) / "agent.json").read_text())
    assert [r["exploiter"] for r in record["hardening"]["rounds"]] == list(two.all_opponents()[-2:])
    with pytest.raises(ConfigError, match="exploiters_per_round differ"):
        harden_run(copy, HardeningRequest(1, FRAMES, 64, ("pursuer",), exploiters=2))
