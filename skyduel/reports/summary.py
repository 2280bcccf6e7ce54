"""The report's verdict: a few sentences at the top, generated from the tables the report holds.

Three questions, each answered from a DataFrame: does the final pursuer do as well as the best
handcrafted pursuer against each evader (a pursuer scorecard table: scored row first, reference rows
after), how often does the final evader escape FRPN (an evader scorecard table, or the baseline-scores
rows), and do later generations beat earlier ones (the generation matrix of pursuer win rates).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["evader_verdict", "generations_verdict", "pursuer_verdict", "verdict"]

_TIE = 0.02  # win rates this close count as a match (a few games of 256)


def pursuer_verdict(table: pd.DataFrame, label: str) -> str | None:
    """Final pursuer vs the best handcrafted pursuer per evader, from a pursuer scorecard table."""
    columns = [c for c in table.columns if c != "mean"]
    if table.empty or len(table) < 2 or not columns:
        return None
    scored, references = table.iloc[0], table.iloc[1:]
    parts, matched = [], 0
    for column in columns:
        best = references[column].astype(float)
        if best.isna().all():
            continue
        name = str(best.idxmax())
        ahead = scored[column] >= best.max() - _TIE
        matched += bool(ahead)
        parts.append(f"{column} {scored[column]:.2f} ({name} {best.max():.2f})")
    if not parts:
        return None
    return (f"Final pursuer {label} matches or beats the best handcrafted pursuer against {matched} of "
            f"{len(parts)} evaders; win rate per evader (best handcrafted in brackets): " + ", ".join(parts)
            + ".")


def evader_verdict(rate: float | None, label: str, references: dict[str, float] | None = None) -> str | None:
    """Final evader's win rate against FRPN, with the handcrafted evaders' rates on the same games."""
    if rate is None or not np.isfinite(rate):
        return None
    text = f"Final evader {label} escapes FRPN in {rate:.0%} of games"
    if references:
        text += " (" + ", ".join(f"{name} {value:.0%}" for name, value in references.items()) + ")"
    return text + "."


def generations_verdict(matrix: pd.DataFrame) -> str | None:
    """Whether later generations beat earlier ones: the off-diagonal cells of the generation matrix."""
    values = matrix.to_numpy(dtype=np.float64)
    size = min(values.shape)
    if size < 2:
        return None
    later_wins, cells = 0, 0
    for row in range(size):
        for column in range(size):
            value = values[row, column]
            if row == column or not np.isfinite(value):
                continue
            cells += 1
            # Pursuer later (row > column): it should win; evader later: the pursuer should lose.
            later_wins += bool(value > 0.5) if row > column else bool(value < 0.5)
    if cells == 0:
        return None
    share = later_wins / cells
    word = "yes" if share >= 0.8 else "mostly" if share >= 0.6 else "no"
    newest = f"pursuer {matrix.index[size - 1]} vs evader {matrix.columns[size - 1]}: {values[-1, -1]:.2f}"
    return (f"Do later generations beat earlier ones? {word}: in {later_wins} of {cells} cross-generation "
            f"pairings the later generation wins (newest pair, {newest}).")


def verdict(pursuer_table: pd.DataFrame | None, pursuer_label: str, evader_rate: float | None,
            evader_label: str, evader_references: dict[str, float] | None,
            matrix: pd.DataFrame | None) -> list[str]:
    """The verdict sentences that the tables support (none for a question without data)."""
    lines = [pursuer_verdict(pursuer_table, pursuer_label) if pursuer_table is not None else None,
             evader_verdict(evader_rate, evader_label, evader_references),
             generations_verdict(matrix) if matrix is not None and not matrix.empty else None]
    return [line for line in lines if line]
