"""``skyduel fly``: pursuit-evasion trials on two Crazyflies (or their simulation with ``--sim``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from skyduel.cli._help import policy_option_help
from skyduel.errors import ConfigError

CHECKLIST = """\
Pre-flight checklist (docs/hardware.md):
  [ ] props-off bench check of the rate axes done after any firmware or frame change
  [ ] both batteries full (the trial is refused below {min_start:.2f} V), guards on
  [ ] motion capture: rigid bodies {bodies} tracked, x forward on each drone, world z up
  [ ] arena {low} .. {high} m clear; nets/people outside the hard fence (arena + {hard:.1f} m)
  [ ] Ctrl-C lands both drones; a second operator holds the emergency stop
"""


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``fly``."""
    parser = subparsers.add_parser(
        "fly", help="fly pursuit-evasion trials on two Crazyflies, or simulated ones with --sim",
        description="Fly pursuit-evasion trials: both drones take off, hover at the evaluation spawn\n"
                    "points, fly the 10 s engagement with the two policies at 50 Hz on motion capture,\n"
                    "and land. With --sim the radio, firmware and motion capture are simulated. Writes\n"
                    "one trial log per trial and the matchup summary table (summary.csv, summary.parquet)\n"
                    "to --out. With --onboard each Crazyflie flies its policy itself (the skyduel firmware\n"
                    "app, docs/how-to/onboard.md): the ground sends each drone its opponent's state on the\n"
                    "app channel instead of setpoints; --onboard --sim runs the exported C policy in the\n"
                    "simulated firmware. Before flying real drones read docs/hardware.md (props-off checks,\n"
                    "safety).",
        epilog="examples:\n"
               "  skyduel fly --pursuer frpn --evader hover --sim --trials 3 --out runs/fly\n"
               "  skyduel fly --pursuer runs/p0/policy.pt --evader circle --uri-pursuer"
               " radio://0/80/2M/E7E7E7E701 \\\n"
               "      --uri-evader radio://0/80/2M/E7E7E7E702 --mocap vicon --mocap-host"
               " 192.168.1.10 --out flights/p0\n"
               "  skyduel fly --pursuer runs/p0/policy.pt --evader build/e0 --onboard --sim"
               " --out runs/onboard",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pursuer", required=True, help=policy_option_help("pursuer", "trial"))
    parser.add_argument("--evader", required=True, help=policy_option_help("evader", "trial"))
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--sim", action="store_true", help="fly simulated Crazyflies (no hardware)")
    target.add_argument("--uri-pursuer", help="cflib URI of the pursuer, e.g. radio://0/80/2M/E7E7E7E701")
    parser.add_argument("--uri-evader", help="cflib URI of the evader")
    parser.add_argument("--mocap", help="motioncapture type: vicon, optitrack, qualisys, vrpn, mock, ...")
    parser.add_argument("--mocap-host", help="motion-capture host name or address")
    parser.add_argument("--body-pursuer", default="cf1", help="rigid-body name of the pursuer (cf1)")
    parser.add_argument("--body-evader", default="cf2", help="rigid-body name of the evader (cf2)")
    parser.add_argument("--platform", default="cf21bl", help="cf21bl (2.1 Brushless, default) or cf2")
    parser.add_argument("--trials", type=int, default=1, help="number of trials (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of spawns and policies (default 0)")
    parser.add_argument("--out", required=True, type=Path, help="folder for trial logs and summary")
    parser.add_argument("--yes", action="store_true", help="do not ask for confirmation before arming")
    parser.add_argument("--onboard", action="store_true",
                        help="the drones run the exported C policy (a policy.pt or an export --c folder)")
    parser.set_defaults(handler=run)


def _check_arguments(args: argparse.Namespace) -> None:
    """Reject incomplete hardware arguments with a message naming what is missing."""
    if args.trials < 1:
        raise ConfigError(f"--trials must be >= 1, got {args.trials}")
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    if not args.sim:
        missing = [flag for flag, value in (("--uri-evader", args.uri_evader), ("--mocap", args.mocap),
                                            ("--mocap-host", args.mocap_host)) if not value]
        if missing:
            raise ConfigError(f"flying real Crazyflies needs {', '.join(missing)} (or use --sim)")


def run(args: argparse.Namespace) -> int:
    """Fly ``--trials`` trials, write one parquet log per trial and DIR/summary.csv/.parquet."""
    from skyduel.game import GameConfig
    from skyduel.hardware.session import hardware_session, simulated_session
    from skyduel.hardware.summary import trials_summary
    from skyduel.hardware.trial_log import write_trial_log
    from skyduel.io import atomic_write_text, atomic_write_with

    _check_arguments(args)
    game = GameConfig()
    pursuer, evader = _policies(args, game)
    bodies = {"pursuer": args.body_pursuer, "evader": args.body_evader}
    if args.sim:
        onboard = {"pursuer": pursuer, "evader": evader} if args.onboard else None
        session = simulated_session(game, seed=args.seed, onboard=onboard)
    else:
        session = hardware_session(args.uri_pursuer, args.uri_evader, args.mocap, args.mocap_host,
                                   bodies=bodies, platform=args.platform, game=game, onboard=args.onboard)
    safety = session.runner.safety.config
    print(CHECKLIST.format(min_start=safety.min_start_voltage, bodies=", ".join(bodies.values()),
                           low=game.arena_low, high=game.arena_high, hard=safety.hard_margin))
    for role, link in session.links.items():
        status = link.telemetry()
        mode = "onboard C policy" if args.onboard else getattr(link, "rate_mode", None) or "simulated"
        print(f"  {role:8s} {link.name}: battery {status.battery_voltage:.2f} V, link "
              f"{'ok' if status.link_ok else 'LOST'}, {mode}")
    if not args.sim and not args.yes and input("Type 'fly' to arm and start: ").strip() != "fly":
        print("not confirmed: nothing flew")
        session.close()
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    logs = []
    try:
        for index in range(args.trials):
            try:
                trial_rng = np.random.default_rng(rng.integers(2**32))
                result = session.runner.run_trial(pursuer, evader, index, trial_rng)
            except KeyboardInterrupt:
                frame = session.runner.log.finish("ABORTED")
                write_trial_log(frame, args.out / f"trial_{index:03d}.parquet")
                logs.append(frame)
                raise
            write_trial_log(result.log, args.out / f"trial_{index:03d}.parquet")
            logs.append(result.log)
            if args.onboard and session.fleet is not None:
                _print_onboard_events(session.fleet, index)
            events = "; ".join(f"{e.drone} {e.kind}" for e in result.events) or "none"
            print(f"trial {index}: {result.outcome} after {result.steps * game.dt:.2f} s "
                  f"(safety events: {events})")
    finally:
        if logs:
            table = trials_summary(logs)
            atomic_write_text(args.out / "summary.csv", table.to_csv(index=False))
            atomic_write_with(args.out / "summary.parquet", lambda path: table.to_parquet(path, index=False))
            print(table.to_string(index=False), file=sys.stdout)
        session.close()
    return 0


def _policies(args: argparse.Namespace, game: object) -> tuple[object, object]:
    """The two policies: C policies for --onboard (exported to OUT/onboard/ROLE if given as policy.pt)."""
    from skyduel.hardware.session import resolve_c_policy, resolve_policy

    if args.onboard:
        return (resolve_c_policy(args.pursuer, "pursuer", args.out / "onboard" / "pursuer"),
                resolve_c_policy(args.evader, "evader", args.out / "onboard" / "evader"))
    return (resolve_policy(args.pursuer, "pursuer", game, args.seed),
            resolve_policy(args.evader, "evader", game, args.seed + 1))


def _print_onboard_events(fleet: object, trial: int) -> None:
    """Print what the simulated onboard apps and firmware logged during the trial (then forget it)."""
    for name, firmware in zip(fleet.names, fleet.firmware, strict=True):
        for time, message in firmware.log:
            print(f"  trial {trial} {name} firmware at {time:.2f} s: {message}")
        firmware.log.clear()
