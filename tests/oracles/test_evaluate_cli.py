"""``skyduel evaluate`` end to end: text and JSON reports, and clean errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from skyduel.cli import main


def test_json_report_has_counts_rates_and_statistics(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["evaluate", "--pursuer", "frpn", "--evader", "hover", "--episodes", "32", "--seed", "1",
                 "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["counts"]) == {"capture", "escape", "pursuer_oob", "evader_oob"}
    assert sum(report["counts"].values()) == 32 == report["episodes"]
    assert report["pursuer_win_rate"] + report["evader_win_rate"] == pytest.approx(1.0)
    assert report["counts"]["capture"] >= 30
    assert 0 < report["statistics"]["duration"] < 10.0
    assert report["condition"] == "evaluation" and report["seed"] == 1


def test_text_report_and_same_seed_same_result(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["evaluate", "--pursuer", "frpn", "--evader", "circle", "--episodes", "8", "--seed", "2",
            "--condition", "training"]
    assert main(argv) == 0
    first = capsys.readouterr().out
    assert "win rate: pursuer" in first and "capture" in first and "mean episode statistics" in first
    assert main(argv) == 0
    assert capsys.readouterr().out == first


@pytest.mark.parametrize(("argv", "message"), [
    (["--pursuer", "nope", "--evader", "hover"], "known policies"),
    (["--pursuer", "hover", "--evader", "apf"], "plays the evader"),
    (["--pursuer", "frpn", "--evader", "missing/dir/policy.pt"], "does not exist"),
    (["--pursuer", "frpn", "--evader", "hover", "--episodes", "0"], "episodes"),
])
def test_bad_input_prints_one_line_and_exits_2(argv: list[str], message: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", *argv]) == 2
    error = capsys.readouterr().err
    assert message in error and "Traceback" not in error


def test_a_learned_policy_path_is_loaded_through_the_ppo_loader(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    torch = pytest.importorskip("torch")
    from skyduel.oracles.ppo import PPO, preset, save_agent
    from skyduel.policy import Role

    torch.set_num_threads(1)
    agent = PPO(24, 4, preset("cpu"), seed=0)
    member = tmp_path / "members" / "evader" / "e0"
    save_agent(member / "policy.pt", agent, Role.EVADER, name="e0")
    assert main(["evaluate", "--pursuer", "frpn", "--evader", str(member), "--episodes", "4", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["evader"] == "e0" and sum(report["counts"].values()) == 4
    wrong_role = ["evaluate", "--pursuer", str(member / "policy.pt"), "--evader", "hover", "--episodes", "2"]
    assert main(wrong_role) == 2
    assert "evader" in capsys.readouterr().err
