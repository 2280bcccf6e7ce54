"""Replays: frames in real time, the arena and outcome drawn, GIF/MP4 writers, trial logs, the CLI."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from skyduel.cli import main
from skyduel.errors import ConfigError
from skyduel.oracles import make_policy
from skyduel.policy import Role
from skyduel.replay import simulate_engagement, trial_engagement
from skyduel.reports.replay import (
    Arena,
    Engagement,
    ReplayScene,
    engagements_from_rollouts,
    render_replay,
)


def _engagement(seconds: float = 2.0, dt: float = 0.02, outcome: int = 1) -> Engagement:
    time = np.arange(round(seconds / dt) + 1) * dt
    circle = np.c_[np.cos(time), np.sin(time), 1.0 + 0.0 * time]
    return Engagement(time, 0.5 * circle, circle, outcome, "test")


def test_gif_has_one_frame_per_fps_tick_of_real_time(tmp_path) -> None:
    path = render_replay(_engagement(2.0), tmp_path / "a.gif", fps=10, dpi=40)
    with Image.open(path) as image:
        assert image.n_frames == 21  # 0.0, 0.1, ..., 2.0 s
        assert image.size == (320, 160)  # 8 x 4 inches at 40 dpi


def test_scene_draws_arena_capture_sphere_and_outcome_label() -> None:
    scene = ReplayScene(_engagement(1.0, outcome=4), Arena(capture_radius=0.25), fps=5)
    top = scene.figure.axes[0]
    assert top.get_xlim()[0] < -2.0 < 2.0 < top.get_xlim()[1]  # the whole box is in view
    sphere = next(a for a in top.patches if hasattr(a, "radius"))
    assert sphere.radius == pytest.approx(0.25)
    scene.update(scene.frames - 1)
    assert "evader out of bounds" in scene.label.get_text() and "t =  1.00 s" in scene.label.get_text()
    first = scene.render(0, 30)
    last = scene.render(scene.frames - 1, 30)
    assert first.shape == last.shape and not np.array_equal(first, last)


def test_writers_and_bad_suffix(tmp_path, monkeypatch) -> None:
    from matplotlib import animation

    with pytest.raises(ConfigError, match=r"\.gif or \.mp4"):
        render_replay(_engagement(), tmp_path / "a.avi")
    if shutil.which("ffmpeg"):
        path = render_replay(_engagement(0.5), tmp_path / "a.mp4", fps=10, dpi=40)
        assert path.stat().st_size > 1000
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    with pytest.raises(ConfigError, match="ffmpeg"):
        render_replay(_engagement(), tmp_path / "b.mp4")


def test_simulated_engagement_is_fixed_by_its_seed() -> None:
    first = simulate_engagement(make_policy("frpn", 1, None, 0), make_policy("hover", 1, None, 1), seed=2)
    again = simulate_engagement(make_policy("frpn", 1, None, 0), make_policy("hover", 1, None, 1), seed=2)
    assert first.outcome == 1  # FRPN captures a hovering evader
    assert np.array_equal(first.pursuer, again.pursuer) and np.array_equal(first.evader, again.evader)
    gap = np.linalg.norm(first.pursuer[-1] - first.evader[-1])
    assert gap < 0.5 < np.linalg.norm(first.pursuer[0] - first.evader[0])


def test_rollouts_and_trial_logs_become_engagements(tmp_path) -> None:
    steps = np.arange(6)
    rollouts = pd.DataFrame({"engagement": 0, "title": "P #1 vs E hover", "step": np.tile(steps, 2),
                             "role": ["pursuer"] * 6 + ["evader"] * 6, "x": np.r_[steps, -steps] * 0.1,
                             "y": 0.0, "z": 1.0, "outcome": 2})
    (engagement,) = engagements_from_rollouts(rollouts, 0.02)
    assert engagement.duration == pytest.approx(0.1) and engagement.outcome == 2
    assert engagement.evader[-1, 0] == pytest.approx(-0.5)
    ticks = 5
    positions = {f"{r}_{a}": np.linspace(0, 1, ticks) for r in ("pursuer", "evader") for a in "xyz"}
    log = pd.DataFrame({"trial": 3, "pursuer": "frpn", "evader": "hover",
                        "time": 10.0 + 0.1 * np.arange(ticks),
                        "phase": ["hover", "engage", "engage", "engage", "land"], "trial_outcome": "CAPTURE",
                        **positions})
    log.to_parquet(tmp_path / "trial.parquet")
    logged = trial_engagement(tmp_path / "trial.parquet")
    assert logged.outcome == 1 and len(logged.time) == 3 and logged.time[0] == 0.0
    with pytest.raises(ConfigError, match="no trial 9"):
        trial_engagement(tmp_path / "trial.parquet", trial=9)


def test_cli_replays_handcrafted_policies(tmp_path, capsys) -> None:
    out = tmp_path / "r.gif"
    assert main(["replay", ".", "--pursuer", "frpn", "--evader", "hover", "--out", str(out), "--fps", "5",
                 "--dpi", "30"]) == 0
    assert out.stat().st_size > 1000 and "capture" in capsys.readouterr().out
    assert main(["replay", ".", "--pursuer", "hover", "--evader", "frpn", "--out", str(out)]) == 2
    assert "plays the evader" in capsys.readouterr().err


def test_run_members_resolve_by_name_and_final(tmp_path) -> None:
    import shutil as copier

    from skyduel.replay import run_member
    from skyduel.runner.members import Member, write_member_json

    for generation in (0, 2):
        folder = tmp_path / "members" / "pursuer" / f"P-gen0{generation}"
        folder.mkdir(parents=True)
        copier.copy("tests/hardware/data/quick_pursuer.pt", folder / "policy.pt")
        write_member_json(folder, Member(role=Role.PURSUER, name=folder.name, kind="learned",
                                         generation=generation))
    assert run_member(tmp_path, "final", "pursuer") == str(tmp_path / "members" / "pursuer" / "P-gen02")
    assert run_member(tmp_path, "P-gen00", "pursuer").endswith("P-gen00")
    assert run_member(tmp_path, "frpn", "pursuer") == "frpn"
    with pytest.raises(ConfigError, match="no learned evader"):
        run_member(tmp_path, "final", "evader")
