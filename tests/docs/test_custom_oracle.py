"""The "your own oracle" tutorial, as a user runs it: its python blocks pasted in order into one script,
run from an empty folder, register the oracle and run a tiny population with it (issue: under 4 minutes);
then its command-line section: the same oracle named by a run config's ``plugins``, ``skyduel run`` with
two worker processes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from tests.docs.blocks import DOCS, page_blocks

PAGE = DOCS / "tutorials" / "custom-oracle.md"
REPO = DOCS.parent


def test_custom_oracle_tutorial_runs_as_one_script(tmp_path: Path) -> None:
    """The script exits 0 within 240 s; the members its oracle made are in the run with their logs."""
    blocks = [block for block in page_blocks(PAGE) if block.language == "python"]
    assert len(blocks) >= 2 and not any(block.markers for block in blocks)
    script = tmp_path / "my_oracle.py"
    script.write_text("\n\n".join(block.source for block in blocks), encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-3000:]
    run = tmp_path / "runs" / "random-search"
    for generation in (0, 1):
        folder = run / "members" / "pursuer" / f"P-gen{generation:02d}"
        member = json.loads((folder / "member.json").read_text(encoding="utf-8"))
        assert member["oracle"] == "random-search" and (folder / "policy.pkl").is_file()
        log = pd.read_csv(folder / "train_log.csv")
        assert list(log["frames"]) == sorted(log["frames"]) and len(log) >= 2
        evader = run / "members" / "evader" / f"E-gen{generation:02d}"
        assert json.loads((evader / "handcrafted.json").read_text(encoding="utf-8")) == {"policy": "apf"}
    newest = json.loads((run / "members" / "pursuer" / "P-gen01" / "member.json").read_text())
    assert newest["warm_start"] == "P-gen00"


@pytest.mark.slow  # ~42 s; the plugins key in two workers is also covered by tests/runner/test_plugins.py
def test_custom_oracle_from_the_command_line_with_two_workers(tmp_path: Path) -> None:
    """The page's last section as a user follows it: the first block saved as ``my_oracle.py``, the TOML
    block as ``random-search.toml``, the ``skyduel run ... --workers 2`` line run from that folder; the
    workers import the module through ``plugins`` and its oracle makes the pursuers."""
    blocks = page_blocks(PAGE)
    oracle = next(block for block in blocks if block.language == "python")
    config = next(block for block in blocks if block.language == "toml" and "plugins" in block.source)
    command = next(block for block in blocks if block.language == "bash").source.split()
    assert command[:3] == ["PYTHONPATH=.", "skyduel", "run"] and "--workers" in command
    (tmp_path / "my_oracle.py").write_text(oracle.source, encoding="utf-8")
    (tmp_path / "random-search.toml").write_text(config.source, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(REPO)]), "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-m", "skyduel.cli", *command[2:]], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "x 2 workers" in done.stdout
    run = tmp_path / command[command.index("--out") + 1]
    for generation in (0, 1):
        folder = run / "members" / "pursuer" / f"P-gen{generation:02d}"
        assert json.loads((folder / "member.json").read_text(encoding="utf-8"))["oracle"] == "random-search"
        assert (folder / "policy.pkl").is_file() and len(pd.read_csv(folder / "train_log.csv")) >= 2
