"""Helpers shared by the figure scripts: reading run directories and saving figures."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from skyduel.errors import ConfigError


def read_outcomes(run: str | Path) -> pd.DataFrame:
    """The outcome counts of a run directory (``game/outcomes.parquet``)."""
    path = Path(run) / "game" / "outcomes.parquet"
    if not path.is_file():
        raise ConfigError(f"{run}: no game/outcomes.parquet (not a run directory, or not started)")
    return pd.read_parquet(path)


def evaluation_win_rates(run: str | Path) -> pd.DataFrame:
    """Final-evaluation pursuer win rates of a run directory: pursuers as rows, evaders as columns."""
    from skyduel.runner.store import pursuer_win_rate

    frame = read_outcomes(run)
    frame = frame[frame["condition"] == "evaluation"]
    return frame.assign(win=pursuer_win_rate(frame)).pivot(index="pursuer", columns="evader", values="win")


def markdown_table(frame: pd.DataFrame, index: bool = True) -> str:
    """A markdown table of ``frame``: floats with two decimals (blank when missing), other values as text;
    with ``index`` the row labels form a first, unnamed column."""
    def cell(value: object) -> str:
        if isinstance(value, float):
            return f"{value:.2f}" if np.isfinite(value) else ""
        return str(value)

    lines = [("| | " if index else "| ") + " | ".join(map(str, frame.columns)) + " |",
             "|---" * (len(frame.columns) + int(index)) + "|"]
    for label, row in zip(frame.index, frame.itertuples(index=False), strict=True):
        lines.append("| " + " | ".join([*([str(label)] if index else []), *map(cell, row)]) + " |")
    return "\n".join(lines)


def write_machine_table(frame: pd.DataFrame, path: str | Path) -> None:
    """Write ``frame`` as a markdown table headed by the machine to ``path`` and print both."""
    import os
    import platform

    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    text = markdown_table(frame)
    Path(path).write_text(f"Machine: {machine}\n\n{text}\n")
    print(f"Machine: {machine}")
    print(text)


def read_mixtures(run: str | Path) -> pd.DataFrame:
    """The opponent mixtures of a run directory (``mixtures.parquet``)."""
    path = Path(run) / "mixtures.parquet"
    if not path.is_file():
        raise ConfigError(f"{run}: no mixtures.parquet")
    return pd.read_parquet(path)


def save(figure: Figure, out: str | Path) -> None:
    """Save ``figure`` to ``out`` (PNG or PDF by suffix) and say where."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=150)
    print(f"wrote {out}")


def labelled_runs(values: list[str]) -> dict[str, Path]:
    """Parse ``LABEL=DIR`` (or bare ``DIR``, labelled by its folder name) arguments."""
    runs = {}
    for value in values:
        label, _, folder = value.rpartition("=")
        runs[label or Path(folder).name] = Path(folder)
    return runs


def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser with the script's docstring."""
    return argparse.ArgumentParser(description=description)
