"""Damaged run directories and interrupted writes (toy world).

For each damage the resume refuses in one line naming the file and the fix, changes nothing on disk, and
after the stated fix continues to a run equal to an undamaged one (the toy world and every evaluation
are seeded, so "equal" is exact here). A full disk (ENOSPC injected into the atomic-write rename) stops a
run with the file named, keeps every earlier file intact, and the resume then finishes it.
"""

from __future__ import annotations

import errno
import json
import os
import shutil

import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.io import DamagedFileError
from skyduel.runner import RunDirectory, resume_run, start_run
from skyduel.runner.integrity import check_member_folder
from tests.runner.conftest import build_toy_config

KEY = ["pursuer", "evader", "condition"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An undamaged finished toy run (no report), read back from disk."""
    root = tmp_path_factory.mktemp("reference") / "run"
    start_run(build_toy_config(), root, report=False)
    return RunDirectory.open(root)


def _copy_of(reference, tmp_path):
    target = tmp_path / "run"
    shutil.copytree(reference.root, target)
    return target


def _snapshot(root) -> dict:
    return {path: path.read_bytes() for path in root.rglob("*") if path.is_file()}


def _assert_equal_to(root, reference) -> None:
    resumed = RunDirectory.open(root)
    progress = json.loads((root / "progress.json").read_text())
    assert progress["completed"] == json.loads((reference.root / "progress.json").read_text())["completed"]
    pd.testing.assert_frame_equal(resumed.outcomes.frame.sort_values(KEY).reset_index(drop=True),
                                  reference.outcomes.frame.sort_values(KEY).reset_index(drop=True))
    pd.testing.assert_frame_equal(resumed.mixtures.frame, reference.mixtures.frame)
    for role in ("pursuer", "evader"):
        for member in reference.learned_members(role):
            name = f"members/{role}/{member.name}/policy.json"
            assert (root / name).read_bytes() == (reference.root / name).read_bytes()


def _truncate(path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _garbage(path) -> None:
    path.write_bytes(os.urandom(64))


def _delete_progress(root) -> None:
    (root / "progress.json").unlink()


def _delete_member(root, member: str) -> None:
    """The fix the message states for a broken member: delete it, progress.json and the outcomes."""
    shutil.rmtree(root / "members" / member, ignore_errors=True)
    _delete_progress(root)
    (root / "game" / "outcomes.parquet").unlink()


DAMAGES = [  # (file, damage, what the message must say, the fix it states)
    ("game/outcomes.parquet", _truncate, "delete it together with progress.json",
     lambda root: ((root / "game/outcomes.parquet").unlink(), _delete_progress(root))),
    ("game/outcomes.parquet", _garbage, "delete it together with progress.json",
     lambda root: ((root / "game/outcomes.parquet").unlink(), _delete_progress(root))),
    ("mixtures.parquet", _garbage, "delete it together with progress.json",
     lambda root: ((root / "mixtures.parquet").unlink(), _delete_progress(root))),
    ("progress.json", _truncate, "delete it and resume", _delete_progress),
    ("progress.json", _garbage, "delete it and resume", _delete_progress),
    ("members/pursuer/P-gen01/policy.json", _garbage, "or delete it,",
     lambda root: _delete_member(root, "pursuer/P-gen01")),
    ("members/evader/E-gen00/member.json", _truncate, "or delete it,",
     lambda root: _delete_member(root, "evader/E-gen00")),
]


@pytest.mark.parametrize(("name", "damage", "advice", "fix"), DAMAGES,
                         ids=[f"{name}-{damage.__name__[1:]}" for name, damage, _, _ in DAMAGES])
def test_a_damaged_file_is_named_nothing_changes_and_the_fix_works(reference, tmp_path, capsys, name, damage,
                                                                   advice, fix) -> None:
    root = _copy_of(reference, tmp_path)
    damage(root / name)
    before = _snapshot(root)
    assert main(["run", "--resume", str(root), "--quiet", "--no-report"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{root / name} is damaged" in err and advice in err, err
    assert _snapshot(root) == before  # nothing was overwritten
    fix(root)
    resume_run(root, report=False)
    _assert_equal_to(root, reference)


def test_a_missing_member_folder_is_named_and_retrained(reference, tmp_path) -> None:
    root = _copy_of(reference, tmp_path)
    folder = root / "members" / "pursuer" / "P-gen01"
    shutil.rmtree(folder)
    before = _snapshot(root)
    with pytest.raises(DamagedFileError, match=r"P-gen01 is damaged \(progress.json records gen01/pursuer"
                                               r"/train as done.*delete it, .*progress.json and .*outcomes"):
        resume_run(root, report=False)
    assert _snapshot(root) == before
    _delete_member(root, "pursuer/P-gen01")
    resume_run(root, report=False)
    _assert_equal_to(root, reference)


def test_a_truncated_policy_checkpoint_is_named_and_a_restored_one_resumes(reference, tmp_path) -> None:
    torch = pytest.importorskip("torch")
    from skyduel.oracles.ppo import PPO, preset, save_agent

    torch.set_num_threads(1)
    root = _copy_of(reference, tmp_path)
    checkpoint = root / "members" / "evader" / "E-gen02" / "policy.pt"
    save_agent(checkpoint, PPO(24, 4, preset("cpu"), seed=0), "evader", name="E-gen02")
    good = checkpoint.read_bytes()
    _truncate(checkpoint)
    progress = json.loads((root / "progress.json").read_text())
    progress["completed"] = progress["completed"][:-1]  # the final evaluation is still to do
    (root / "progress.json").write_text(json.dumps(progress))
    before = _snapshot(root)
    with pytest.raises(DamagedFileError, match=f"{checkpoint} is damaged .*restore the folder"):
        resume_run(root, report=False)
    assert _snapshot(root) == before
    with pytest.raises(DamagedFileError, match="not a readable skyduel PPO checkpoint"):
        check_member_folder(checkpoint.parent, root)
    checkpoint.write_bytes(good)  # restored from a copy
    resume_run(root, report=False)
    _assert_equal_to(root, reference)


class _FullDiskAfter:
    """An ``os.replace`` that fails with ENOSPC from its ``count``-th call on (the disk filled up)."""

    def __init__(self, count: int) -> None:
        self.count, self.calls, self.failed = count, 0, None

    def __call__(self, source, target) -> None:
        self.calls += 1
        if self.calls >= self.count:
            self.failed = self.failed or target
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        os.replace(source, target)


@pytest.mark.parametrize("count", [4, 12, 30])
def test_a_full_disk_stops_the_run_cleanly_and_the_resume_finishes_it(reference, tmp_path, monkeypatch,
                                                                      capsys, count: int) -> None:
    root = tmp_path / "run"
    fault = _FullDiskAfter(count)
    monkeypatch.setattr("skyduel.io._replace", fault)
    config = tmp_path / "config.toml"
    config.write_text(build_toy_config().to_toml())
    assert main(["run", str(config), "--out", str(root), "--quiet", "--no-report"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"writing {fault.failed} failed (No space left on device)" in err and len(err.splitlines()) == 1
    assert not list(root.rglob("*.tmp"))  # no temporary file left behind
    RunDirectory.open(root)  # every file written before the fault reads back
    if (root / "progress.json").is_file():
        assert json.loads((root / "progress.json").read_text())["completed"]
    monkeypatch.undo()
    resume_run(root, report=False)
    _assert_equal_to(root, reference)


def test_report_on_a_half_finished_run_is_partial_and_says_so(reference, tmp_path, capsys) -> None:
    root = _copy_of(reference, tmp_path)
    progress = json.loads((root / "progress.json").read_text())
    cut = progress["completed"].index("gen02/pursuer/mixture")
    progress["completed"] = progress["completed"][:cut]
    (root / "progress.json").write_text(json.dumps(progress))
    frame = pd.read_parquet(root / "game" / "outcomes.parquet")
    frame[frame["condition"] == "training"].to_parquet(root / "game" / "outcomes.parquet", index=False)
    assert main(["report", str(root)]) == 0
    assert "PARTIAL (run not finished)" in capsys.readouterr().out
    text = (root / "report" / "report.md").read_text()
    assert "PARTIAL" in text.splitlines()[0]
    assert f"This run is not finished: {cut} steps are recorded (last: {progress['completed'][-1]})" in text
    assert "skyduel run --resume" in text
    resume_run(root, report=True)  # and the run still finishes, with a full report
    assert "PARTIAL" not in (root / "report" / "report.md").read_text()
