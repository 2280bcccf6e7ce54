"""report.html in a real browser: headless Chromium loads every figure and replay (skipped without it).

Install Chromium for this test: ``apt-get install chromium`` (Debian/Ubuntu) or any Chrome/Chromium
on PATH as ``chromium``, ``chromium-browser``, ``google-chrome`` or named by ``$CHROMIUM``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

from skyduel.reports import Report, heatmap_figure, trajectories_figure, write_report
from skyduel.reports.replay import Engagement, render_replay
from skyduel.reports.writer import Media, Verdict

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
CHROMIUM = os.environ.get("CHROMIUM") or next((shutil.which(n) for n in _CANDIDATES if shutil.which(n)), None)

# Runs after load: the title becomes a JSON list of (alt, loaded, width, height) per image.
_CHECK = ("<script>window.addEventListener('load', () => { document.title = JSON.stringify("
          "Array.from(document.images).map(i => [i.alt, i.complete && i.naturalWidth > 0, i.naturalWidth, "
          "i.naturalHeight])); });</script>")


def _report(folder) -> None:
    """A report with a figure, a trajectory panel and two GIF replays, as build_report writes them."""
    time = np.arange(51) * 0.02
    engagement = Engagement(time, np.c_[np.cos(time), np.sin(time), 1 + 0 * time],
                            np.c_[np.sin(time), np.cos(time), 1 + 0 * time], 1, "P #1 vs E hover")
    gifs = []
    for index in range(2):
        path = render_replay(engagement, folder / f"replay{index}.gif", fps=10, dpi=40)
        gifs.append(Media(f"replays/engagement{index}.gif", path.read_bytes(), engagement.title))
    steps = np.arange(5)
    rollouts = pd.DataFrame({"engagement": 0, "title": "P #1 vs E hover", "step": np.tile(steps, 2),
                             "role": ["pursuer"] * 5 + ["evader"] * 5, "x": np.r_[steps, steps] * 0.2,
                             "y": 0.0, "z": 1.0, "outcome": 1})
    matrix = pd.DataFrame([[0.5, 0.2], [0.9, 0.5]], index=["Pre", "#1"], columns=["Pre", "#1"])
    report = Report("browser check")
    report.section("Verdict", Verdict("Final pursuer #1 matches FRPN."))
    report.section("Heatmap", ("heatmap", heatmap_figure(matrix)), matrix)
    report.section("Engagements", ("trajectories", trajectories_figure(rollouts)), *gifs)
    write_report(report, folder)


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_headless_chromium_loads_every_image_and_replay(tmp_path) -> None:
    _report(tmp_path)
    page = (tmp_path / "report.html").read_text()
    checked = tmp_path / "checked.html"
    checked.write_text(page.replace("</body>", _CHECK + "</body>"))
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000",
               "--dump-dom", checked.as_uri()]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    title = result.stdout.split("<title>", 1)[1].split("</title>", 1)[0]
    images = json.loads(title.replace("&quot;", '"'))
    assert [alt for alt, *_ in images] == ["heatmap", "trajectories", "P #1 vs E hover", "P #1 vs E hover"]
    assert all(loaded for _, loaded, *_ in images), images
    widths = [width for _, _, width, _ in images]
    assert widths[2:] == [320, 320]  # the GIFs decode at their own size (8 x 4 inches at 40 dpi)
