"""``skyduel scorecard POLICY``: the paper's evaluation protocol of one policy against the standard pool.

POLICY is a ``policy.pt`` file, a member folder, a run's deployable agent (``RUN/agents/pursuer``: the
Nash mixture of the final populations, one member drawn per game) or a handcrafted policy name. A
pursuer is scored against the hover, circle, lemniscate and APF evaders, an evader against FRPN and the
MPC pursuer (``--against`` adds run members or other names; ``--pool heldout`` plays the held-out pool
instead); the FRPN and MPC pursuers (for a pursuer) or the APF and MPC evaders (for an evader) play the
same games as reference rows (FRPN or APF alone against the held-out pool). Evaluation spawn, nominal
dynamics, deterministic actors, games fixed by ``--seed``. ``--csv FILE`` saves the rows;
``--compare OLD.csv`` prints the change from an earlier scorecard.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from skyduel.cli._help import plain
from skyduel.errors import ConfigError

__all__ = ["add_parser", "run"]

EXAMPLE = "  skyduel scorecard runs/quick/members/pursuer/P-gen02 --episodes 256 --csv scorecard.csv"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``scorecard`` verb."""
    parser = subparsers.add_parser("scorecard", help="score one policy against the standard opponents",
                                   description=plain(__doc__), epilog=f"example:\n{EXAMPLE}",
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", metavar="POLICY", help="policy.pt, member folder or handcrafted name")
    parser.add_argument("--role", choices=("pursuer", "evader"), default=None,
                        help="role of POLICY (default: read from the checkpoint or the registry)")
    parser.add_argument("--episodes", type=int, default=256, help="games per opponent (default 256)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the fixed games (default 0)")
    parser.add_argument("--against", nargs="+", default=[], metavar="MEMBER",
                        help="more opponents: member folders, policy.pt files or policy names")
    parser.add_argument("--pool", nargs="+", default=None, metavar="NAME",
                        help="replace the standard opponents: names, or a pool: 'standard', 'heldout' "
                             "(opponents no training path plays: skyduel.oracles.heldout)")
    parser.add_argument("--references", nargs="*", default=None, metavar="NAME",
                        help="replace the reference policies (none: no reference rows)")
    parser.add_argument("--agent-rule", choices=("nash", "best_member"), default="nash",
                        help="how a run's agent folder (RUN/agents/<role>) plays: its Nash mixture, one "
                             "member drawn per game (default), or its best worst-case member")
    parser.add_argument("--config", type=Path, default=None, help="GameConfig TOML file (default: paper)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument("--csv", type=Path, default=None, metavar="FILE", help="save the rows as CSV")
    parser.add_argument("--compare", type=Path, default=None, metavar="OLD.csv",
                        help="also print the change from an earlier scorecard CSV")
    parser.set_defaults(handler=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Run the scorecard and print it; returns the exit code."""
    from skyduel.config import load_toml
    from skyduel.game import GameConfig
    from skyduel.scorecard import compare_scorecards, read_scorecard, scorecard

    if args.episodes < 1:
        raise ConfigError(f"--episodes must be at least 1, got {args.episodes}")
    earlier = read_scorecard(args.compare) if args.compare is not None else None
    config = load_toml(GameConfig, args.config) if args.config is not None else GameConfig()
    card = scorecard(args.policy, args.role, episodes=args.episodes, seed=args.seed, against=args.against,
                     pool=args.pool, references=args.references, config=config,
                     progress=lambda line: print(line, file=sys.stderr, flush=True),
                     agent_rule=args.agent_rule)
    if args.csv is not None:
        card.write_csv(args.csv)
    comparison = compare_scorecards(earlier, card) if earlier is not None else None
    if args.json:
        summary = card.to_dict()
        if comparison is not None:
            summary["compare"] = comparison.reset_index().to_dict(orient="records")
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(card.format_text())
        if comparison is not None:
            print(f"\nchange from {args.compare}:")
            print(comparison.to_string(float_format=lambda v: f"{v:.3f}"))
        if args.csv is not None:
            print(f"\nrows saved to {args.csv}")
    return 0
