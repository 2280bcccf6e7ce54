"""``skyduel replay RUN_OR_LOG``: render one engagement as an animation (top and side views).

RUN_OR_LOG is a run directory (``--pursuer``/``--evader`` are its member names such as ``P-gen02``,
``final`` for the newest, handcrafted names or policy paths; ``--seed`` picks the game of the evaluation
protocol), a policy-free ``.`` (handcrafted names or paths on the paper's game), or a hardware trial's
parquet log (``--trial`` picks the trial). The animation shows the arena box, both drones with trails, the
capture sphere and a time/outcome label; ``.gif`` is written with Pillow, ``.mp4`` needs ffmpeg.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from skyduel.cli._help import plain
from skyduel.errors import ConfigError

__all__ = ["add_parser", "run"]

EXAMPLE = "  skyduel replay runs/quick --pursuer final --evader hover --out replay.gif"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``replay`` verb."""
    parser = subparsers.add_parser("replay", help="render one engagement (simulated or logged) as a GIF/MP4",
                                   description=plain(__doc__), epilog=f"example:\n{EXAMPLE}",
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", metavar="RUN_OR_LOG", help="run directory, '.', or a trial log .parquet")
    parser.add_argument("--pursuer", default=None, help="pursuer: member name, final, policy name or path")
    parser.add_argument("--evader", default=None, help="evader: member name, final, policy name or path")
    parser.add_argument("--seed", type=int, default=0, help="game of the evaluation protocol (default 0)")
    parser.add_argument("--trial", type=int, default=None, help="trial of a log (default: the first)")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE.gif|.mp4",
                        help="output file (default replay.gif)")
    parser.add_argument("--fps", type=float, default=25.0, help="frames per second of real time (default 25)")
    parser.add_argument("--dpi", type=int, default=72, help="resolution (default 72: 576 x 288 pixels)")
    parser.set_defaults(handler=run)
    return parser


def _engagement(args: argparse.Namespace) -> tuple[Any, Any]:
    """The engagement and the arena to draw, from a log or a simulated game."""
    from skyduel.game import GameConfig
    from skyduel.replay import run_game_config, run_member, simulate_engagement, trial_engagement
    from skyduel.reports.replay import Arena
    from skyduel.scorecard import resolve_policy

    source = Path(args.source)
    if source.suffix == ".parquet":
        return trial_engagement(source, args.trial), Arena.of(GameConfig())
    if not source.is_dir():
        raise ConfigError(f"{source}: neither a run directory nor a trial log (.parquet)")
    if args.pursuer is None or args.evader is None:
        raise ConfigError("replaying a simulated game needs --pursuer and --evader")
    is_run = (source / "config.toml").is_file()
    config = run_game_config(source) if is_run else GameConfig()
    specs = {role: run_member(source, getattr(args, role), role) if is_run else getattr(args, role)
             for role in ("pursuer", "evader")}
    pursuer = resolve_policy(specs["pursuer"], "pursuer", 1, config, args.seed)
    evader = resolve_policy(specs["evader"], "evader", 1, config, args.seed + 1)
    return simulate_engagement(pursuer, evader, args.seed, config), Arena.of(config)


def run(args: argparse.Namespace) -> int:
    """Build the engagement, render it and print the file and timings."""
    from skyduel.reports.replay import OUTCOME_LABELS, render_replay

    out = args.out or Path("replay.gif")
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise ConfigError(f"--out {out}: a replay is written as .gif or .mp4")
    began = time.perf_counter()
    engagement, arena = _engagement(args)
    simulated = time.perf_counter() - began
    render_replay(engagement, out, arena, fps=args.fps, dpi=args.dpi)
    rendered = time.perf_counter() - began - simulated
    print(f"replay: {out} ({engagement.title}; {engagement.duration:.2f} s, "
          f"{OUTCOME_LABELS.get(engagement.outcome, '?')}; engagement {simulated:.1f} s, "
          f"rendering {rendered:.1f} s)")
    return 0
