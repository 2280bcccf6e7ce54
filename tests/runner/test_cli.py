"""The run / report / compare verbs on the toy world, and their refusals of bad input."""

from __future__ import annotations

import pytest

from skyduel.cli import main
from tests.runner.conftest import build_toy_config


def _write_config(tmp_path, method: str = "amspbh", seed: int = 0):
    path = tmp_path / f"{method}-{seed}.toml"
    path.write_text(build_toy_config(method, seed=seed).to_toml())
    return path


def test_run_report_compare_round_trip(tmp_path, capsys) -> None:
    first, second = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(_write_config(tmp_path)), "--out", str(first), "--quiet", "--no-report"]) == 0
    assert main(["run", str(_write_config(tmp_path, "amsdrl")), "--out", str(second), "--quiet",
                 "--no-report"]) == 0
    assert "vs hover" in capsys.readouterr().out
    assert main(["report", str(first)]) == 0
    assert (first / "report" / "report.html").is_file()
    out = tmp_path / "cmp"
    assert main(["compare", str(first), str(second), "--out", str(out), "--episodes", "16", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "balanced" in printed and "amsdrl" in printed
    assert (out / "figures" / "cross_method.png").is_file()
    assert (out / "tables" / "cross_method.csv").is_file()
    assert "<caption>Per run</caption>" in (out / "report.html").read_text()
    assert main(["compare", str(first), str(second), "--out", str(out), "--episodes", "16", "--quiet"]) == 0


@pytest.mark.parametrize(("argv", "needle"), [
    (["run", "--method", "bogus"], "unknown method 'bogus'"),
    (["run", "missing.toml"], "does not exist"),
    (["run", "--resume", "nowhere"], "not a run directory"),
    (["report", "nowhere"], "not a run directory"),
    (["compare", "nowhere"], "not a run directory"),
])
def test_bad_input_exits_2_with_a_message(tmp_path, monkeypatch, capsys, argv, needle) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_resume_and_out_refusals(tmp_path, capsys) -> None:
    config = _write_config(tmp_path)
    run = tmp_path / "run"
    assert main(["run", str(config), "--out", str(run), "--quiet", "--no-report"]) == 0
    assert main(["run", str(config), "--out", str(run), "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["run", "--resume", str(run), "--seed", "5", "--quiet"]) == 2
    assert "seed: 0 -> 5" in capsys.readouterr().err
    assert main(["run", "--resume", str(run), "--out", str(run)]) == 2
    assert main(["compare", str(run), "--out", str(config.parent / config.name), "--quiet"]) == 2
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("keep me")
    assert main(["compare", str(run), "--out", str(tmp_path / "busy"), "--quiet"]) == 2
    assert (tmp_path / "busy" / "x").read_text() == "keep me"
