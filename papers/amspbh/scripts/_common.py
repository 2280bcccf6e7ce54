"""Helpers shared by the figure scripts: reading run directories and saving figures."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from skyduel.errors import ConfigError


def read_outcomes(run: str | Path) -> pd.DataFrame:
    """The outcome counts of a run directory (``game/outcomes.parquet``)."""
    path = Path(run) / "game" / "outcomes.parquet"
    if not path.is_file():
        raise ConfigError(f"{run}: no game/outcomes.parquet (not a run directory, or not started)")
    return pd.read_parquet(path)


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
