"""The scorecard: one policy under the paper's evaluation protocol against the standard pool of the other
role.

Protocol: evaluation spawn (the paper's fixed positions within 0.1 m), nominal dynamics, deterministic
actors (learned policies load their deterministic actor), and fixed games: every game's spawn and every
trajectory evader's path come from ``skyduel.matchup.matchup_rng(seed, slot, opponent)`` keyed by
the *slot* ("scored") rather than the policy's name, so the scored policy and each handcrafted reference
policy play exactly the same games against each opponent.

Pool (the opponents): a pursuer faces the hover, circle, lemniscate and APF evaders; an evader faces FRPN
and the MPC pursuer; run members given with ``against`` are added. ``pool`` may name a pool: ``standard``
or ``heldout`` (``skyduel.oracles.heldout.HELDOUT_POOL``: opponents no training path ever plays).
Reference rows: FRPN and the MPC pursuer for a pursuer; the APF and MPC evaders for an evader (against the
held-out pool FRPN or APF alone, the references of the goals on it). Win rates are those of the row's
role (pursuer: capture or evader out of bounds; evader: escape or pursuer out of bounds).

The long table (``Scorecard.results``) is what ``write_csv`` saves; ``compare_scorecards`` lines up two of
them (a later run against an earlier one) per policy and opponent.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.policy import Policy, Role, opposite

__all__ = [
    "HELDOUT_REFERENCES",
    "REFERENCES",
    "RESULT_COLUMNS",
    "STANDARD_POOL",
    "Scorecard",
    "compare_scorecards",
    "expand_pool",
    "read_scorecard",
    "resolve_policy",
    "scorecard",
]

STANDARD_POOL: dict[Role, tuple[str, ...]] = {
    Role.PURSUER: ("hover", "circle", "lemniscate", "apf"),  # the evaders a pursuer is scored against
    Role.EVADER: ("frpn", "mpc_pursuer"),  # the pursuers an evader is scored against
}
"""Opponents of a scored policy, by the scored policy's role."""
REFERENCES: dict[Role, tuple[str, ...]] = {
    Role.PURSUER: ("frpn", "mpc_pursuer"),
    Role.EVADER: ("apf", "mpc_evader"),
}
"""Handcrafted policies of the scored role that play the same games as the scored policy."""
HELDOUT_REFERENCES: dict[Role, tuple[str, ...]] = {Role.PURSUER: ("frpn",), Role.EVADER: ("apf",)}
"""References when the pool names the held-out pool: the training pool's own handcrafted policy of the
scored role (the goals on the held-out pool compare with its rates; the MPC is too slow to add)."""
RESULT_COLUMNS = ("policy", "kind", "role", "opponent", "episodes", "capture", "escape", "pursuer_oob",
                  "evader_oob", "win_rate", "seconds", "seed", "condition")
_SLOT = "scored"  # the engine's name of the row policy: same games for every row


def resolve_policy(spec: str | Path | Policy, role: Role | str | None, num_envs: int,
                   config: Any | None = None, seed: int = 0, agent_rule: str = "nash") -> Policy:
    """A policy from a registered name, a ``policy.pt`` or member folder, a run's deployable agent folder
    (``RUN/agents/<role>``: its Nash mixture, or its best member with ``agent_rule="best_member"``), or a
    ``Policy``; checks the role."""
    from skyduel.oracles.mixture_policy import is_agent_folder, load_agent_policy

    wanted = Role(role) if role is not None else None
    if not isinstance(spec, str | Path):
        policy = spec
    elif is_agent_folder(spec):
        policy = load_agent_policy(spec, num_envs, config, seed, rule=agent_rule)
    elif Path(spec).exists():
        import torch

        from skyduel.oracles.ppo import load_policy

        torch.set_num_threads(1)
        path = Path(spec)
        policy = load_policy(path, wanted)
        if path.is_dir() or path.name == "policy.pt":  # a member folder: its name (P-gen02) names it
            policy.name = (path if path.is_dir() else path.parent).resolve().name or policy.name
    else:
        text = str(spec)
        if any(sep in text for sep in ("/", "\\")) or text.endswith((".pt", ".onnx")):
            raise ConfigError(f"{text} does not exist")
        from skyduel.oracles import make_policy, policy_entry, policy_names

        try:
            entry = policy_entry(text)
        except UnknownNameError:
            raise UnknownNameError(f"{text!r} is neither a file nor a known policy; known policies: "
                                   f"{', '.join(policy_names())}") from None
        if wanted is not None and entry.role is not wanted:
            raise ConfigError(f"{text!r} plays the {entry.role.value}, not the {wanted.value}")
        policy = make_policy(text, num_envs, config, seed)
    if wanted is not None and Role(policy.role) is not wanted:
        raise ConfigError(f"{spec} plays the {Role(policy.role).value}, not the {wanted.value}")
    return policy


@dataclasses.dataclass
class Scorecard:
    """The results of one scorecard: one row per (policy, opponent), in ``RESULT_COLUMNS``."""

    subject: str
    role: Role
    results: pd.DataFrame

    @property
    def opponents(self) -> list[str]:
        """Opponent names in pool order."""
        return list(dict.fromkeys(self.results["opponent"]))

    def table(self) -> pd.DataFrame:
        """Win rates of the row's role: rows scored policy then references, columns opponents, plus mean."""
        wide = self.results.pivot_table(index="policy", columns="opponent", values="win_rate", sort=False)
        wide = wide.reindex(index=list(dict.fromkeys(self.results["policy"])), columns=self.opponents)
        wide["mean"] = wide.mean(axis=1)
        wide.index.name = f"{self.role.value} win rate"
        wide.columns.name = None
        return wide

    def format_text(self) -> str:
        """A plain-text table with the protocol in the header."""
        first = self.results.iloc[0]
        header = (f"scorecard of {self.subject} ({self.role.value}): {int(first['episodes'])} games per "
                  f"opponent, condition {first['condition']}, seed {int(first['seed'])}; "
                  f"{self.role.value} win rate (rows after the first: handcrafted references on the same "
                  "games)")
        table = self.table()
        width = max(len(str(name)) for name in [*table.index, table.index.name])
        columns = list(table.columns)
        lines = [header, " ".join([f"{table.index.name:<{width}}", *(f"{c:>12}" for c in columns)])]
        for name, row in table.iterrows():
            cells = ("" if np.isnan(row[c]) else f"{row[c]:.3f}" for c in columns)
            lines.append(" ".join([f"{name:<{width}}", *(f"{cell:>12}" for cell in cells)]))
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary: subject, role, the wide table and the long rows."""
        table = self.table()
        return {"subject": self.subject, "role": self.role.value,
                "table": {str(k): {c: (None if np.isnan(v) else float(v)) for c, v in row.items()}
                          for k, row in table.iterrows()},
                "results": self.results.to_dict(orient="records")}

    def write_csv(self, path: str | Path) -> None:
        """Save the long rows atomically (``read_scorecard`` reads them back)."""
        from skyduel.io import atomic_write_with

        frame = self.results.assign(subject=self.subject)
        atomic_write_with(Path(path), lambda target: frame.to_csv(target, index=False))


def read_scorecard(path: str | Path) -> Scorecard:
    """Read a scorecard CSV written by ``Scorecard.write_csv``."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such scorecard file")
    frame = pd.read_csv(path)
    missing = [c for c in (*RESULT_COLUMNS, "subject") if c not in frame.columns]
    if missing or frame.empty:
        raise ConfigError(f"{path} is not a scorecard CSV (missing columns {missing or 'rows'})")
    subject = str(frame["subject"].iloc[0])
    role = Role(str(frame.loc[frame["kind"] == "scored", "role"].iloc[0]))
    return Scorecard(subject, role, frame.loc[:, list(RESULT_COLUMNS)])


def compare_scorecards(before: Scorecard, after: Scorecard) -> pd.DataFrame:
    """Win rates of both per (policy, opponent) they share, and ``after - before``; the scored rows are
    matched by kind, so a new member is compared with the old one."""
    def keyed(card: Scorecard) -> pd.DataFrame:
        frame = card.results.copy()
        frame["row"] = np.where(frame["kind"] == "scored", "(scored)", frame["policy"])
        return frame.set_index(["row", "opponent"])[["win_rate", "episodes"]]

    joined = keyed(before).merge(keyed(after), how="inner", left_index=True, right_index=True,
                                 suffixes=("_before", "_after"))
    joined["delta"] = joined["win_rate_after"] - joined["win_rate_before"]
    return joined


def _counts_frame(entries: pd.DataFrame, policy: str, kind: str, role: Role, seconds: float, seed: int,
                  names: dict[str, str]) -> pd.DataFrame:
    """Turn one engine pass (slot names) into scorecard rows of ``policy``."""
    other = opposite(role).value
    frame = pd.DataFrame({"policy": policy, "kind": kind, "role": role.value,
                          "opponent": entries[other].map(names), "episodes": entries["episodes"]})
    from skyduel.game import PURSUIT_EVASION

    for column in PURSUIT_EVASION.outcomes:
        frame[column] = entries[column].astype(np.int64).to_numpy()
    wins = sum(frame[column] for column in PURSUIT_EVASION.wins_for(role.value))
    frame["win_rate"] = wins / frame["episodes"].clip(lower=1)
    frame["seconds"] = seconds
    frame["seed"] = seed
    frame["condition"] = "evaluation"
    return frame


def expand_pool(pool: Sequence[str] | None, role: Role) -> list[str]:
    """Opponent names of ``pool`` for a scored ``role``: None is the standard pool, and a pool name in it
    (``standard``, ``heldout``) stands for that pool's opponents."""
    from skyduel.oracles.heldout import HELDOUT_POOL

    named = {"standard": STANDARD_POOL[role], "heldout": HELDOUT_POOL[role]}
    return [name for spec in (["standard"] if pool is None else pool)
            for name in (named[spec] if isinstance(spec, str) and spec in named else (spec,))]


def _unique_names(names: Sequence[str]) -> list[str]:
    """Names made unique by a ``#k`` suffix on repeats."""
    seen: dict[str, int] = {}
    result = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        result.append(name if seen[name] == 1 else f"{name}#{seen[name]}")
    return result


def scorecard(policy: str | Path | Policy, role: Role | str | None = None, *, episodes: int = 256,
              seed: int = 0, against: Sequence[str | Path | Policy] = (),
              pool: Sequence[str] | None = None, references: Sequence[str] | None = None,
              config: Any | None = None, progress: Callable[[str], None] | None = None,
              agent_rule: str = "nash") -> Scorecard:
    """Score ``policy`` (name, path, agent folder or Policy) against the pool of the other role, with
    reference rows (``agent_rule``: how an agent folder plays, see ``resolve_policy``).

    ``pool`` replaces the standard opponents (``standard`` and ``heldout`` name pools, see ``expand_pool``)
    and ``references`` the reference policies (``()`` for none);
    ``against`` adds opponents (names, member paths or policies). ``progress`` gets one line per row.
    """
    from skyduel.game import GameConfig, Matchup, pursuit_evasion_player

    if episodes < 1:
        raise ConfigError(f"episodes must be at least 1, got {episodes}")
    config = config if config is not None else GameConfig()
    if role is None and isinstance(policy, str | Path) and not Path(policy).exists():
        from skyduel.oracles import policy_entry

        with contextlib.suppress(UnknownNameError):  # resolve_policy names the problem
            role = policy_entry(str(policy)).role
    subject = resolve_policy(policy, role, episodes, config, seed, agent_rule)
    role = Role(subject.role)
    other = opposite(role)
    opponent_specs = [*expand_pool(pool, role), *against]
    if not opponent_specs:
        raise ConfigError("the scorecard needs at least one opponent")
    opponents = [resolve_policy(spec, other, episodes, config, seed + 1 + k)
                 for k, spec in enumerate(opponent_specs)]
    keys = _unique_names([str(o.name) for o in opponents])
    names = dict(zip(keys, keys, strict=True))
    rows: list[tuple[str, str, Policy]] = [(str(subject.name), "scored", subject)]
    if references is None:
        references = HELDOUT_REFERENCES[role] if "heldout" in (pool or ()) else REFERENCES[role]
    for name in references:
        if name != subject.name:
            rows.append((name, "reference", resolve_policy(name, role, episodes, config, seed)))
    play = pursuit_evasion_player(config, "evaluation")
    frames = []
    for label, kind, row_policy in rows:
        policies = {_SLOT: row_policy, **dict(zip(keys, opponents, strict=True))}
        matchups = [Matchup(_SLOT, key, episodes) if role is Role.PURSUER else Matchup(key, _SLOT, episodes)
                    for key in keys]
        began = time.perf_counter()
        entries = play(policies, matchups, seed)
        seconds = time.perf_counter() - began
        frame = _counts_frame(entries, label, kind, role, seconds, seed, names)
        frames.append(frame)
        if progress is not None:
            rates = ", ".join(f"{opponent} {rate:.2f}"
                              for opponent, rate in zip(frame["opponent"], frame["win_rate"], strict=True))
            progress(f"scorecard: {label} ({kind}) {rates} [{seconds:.0f} s]")
    results = pd.concat(frames, ignore_index=True).loc[:, list(RESULT_COLUMNS)]
    return Scorecard(str(subject.name), role, results)
