"""The hardening table over seeds: per run, a role's agent (the pursuer's by default) before and after
``skyduel harden``, each round's exploiter against the mixture it trained on, and fresh exploiters against
the run's agent and the hardened one, beside FRPN's exploit with the same budget (for a pursuer). A round
with several exploiters (``skyduel harden --exploiters N``) lists each one's win rate.

    python papers/amspbh/scripts/hardening_table.py OUT [--seeds 0 1 2 3 4 5] [--role pursuer]
        [--frames 4000000]

Reads only what is cached (``OUT/quick-s<seed>/hardening/<frames>/``, ``.../exploit/<role>-agent-<frames>``
and ``<role>-hardened-<frames>``; ``OUT/exploit-frpn-<frames>`` for the reference, where ``goal_table.py``
caches it); a missing piece reads "n/a". Every rate is over the evaluation protocol's games (256 per
exploiter unless the cache says otherwise); "fresh" exploiters are ``skyduel exploit`` seeds, never one of
the hardening rounds'. Seeds 3-5 are confirmation seeds. Writes ``OUT/hardening_table.md`` (the evader's:
``OUT/hardening_table_evader.md``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from _common import write_machine_table

from skyduel.errors import ConfigError
from skyduel.runner.agents import read_agents
from skyduel.runner.exploit import read_exploit_result
from skyduel.runner.hardening import read_hardened_agents, read_hardening

CONFIRMATION_SEEDS = {3, 4, 5}


def _mixture(agent) -> str:
    """``frpn 0.22, P-gen00 0.53``: the support of an agent's mixture."""
    return ", ".join(f"{name} {p:.2f}" for name, p in agent.support(0.005).items())


def _fresh(folder: Path) -> str:
    """The mean win rate of the cached fresh exploiters in ``folder`` with its interval, or n/a."""
    if not (folder / "manifest.json").is_file():
        return "n/a"
    result = read_exploit_result(folder)
    if not result.scores:
        return "n/a"
    low, high = result.seed_interval()
    seeds = len(result.scores)
    return f"{result.mean_win_rate:.2f} [{low:.2f}, {high:.2f}] ({seeds} seed{'s' if seeds > 1 else ''})"


def seed_row(folder: Path, role: str, frames: int) -> dict[str, str]:
    """One run's cells."""
    from skyduel.policy import Role

    row = {"agent": _mixture(read_agents(folder)[Role(role)])}
    try:
        state = read_hardening(folder, frames).get(Role(role))
    except ConfigError:
        state = None
    for played in state.rounds if state is not None else ():  # a round's exploiters, " / " between them
        key = f"round {played.round} exploiter vs the agent it trained on"
        rate = f"{played.exploiter_win_rate:.2f}"
        row[key] = f"{row[key]} / {rate}" if key in row else rate
    hardened = read_hardened_agents(folder).get(Role(role))
    row["hardened agent"] = _mixture(hardened) if hardened is not None else "n/a"
    row["fresh exploiter vs agent"] = _fresh(folder / "exploit" / f"{role}-agent-{frames}" / "target")
    row["fresh exploiter vs hardened agent"] = _fresh(folder / "exploit" / f"{role}-hardened-{frames}"
                                                      / "target")
    return row


def main() -> int:
    """Print and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="folder holding one run directory per seed (quick-s<seed>)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4, 5])
    parser.add_argument("--role", choices=("pursuer", "evader"), default="pursuer")
    parser.add_argument("--frames", type=int, default=4_000_000)
    args = parser.parse_args()
    out = Path(args.out)
    rows = {}
    for seed in args.seeds:
        label = f"seed {seed}" + (" (confirmation)" if seed in CONFIRMATION_SEEDS else "")
        rows[label] = seed_row(out / f"quick-s{seed}", args.role, args.frames)
    table = pd.DataFrame(rows).T.fillna("n/a")
    reference = {"pursuer": "frpn", "evader": "apf"}[args.role]
    cached = _fresh(out / f"exploit-{reference}-{args.frames}")
    if cached != "n/a" or args.role == "pursuer":  # the evader's yardstick, APF, is rarely cached
        table[f"fresh exploiter vs {reference}"] = cached
    with pd.option_context("display.max_colwidth", None, "display.width", 250):
        print(table.to_string())
    write_machine_table(table, out / ("hardening_table.md" if args.role == "pursuer"
                                      else f"hardening_table_{args.role}.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
