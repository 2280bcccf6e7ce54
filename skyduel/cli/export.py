"""``skyduel export POLICY --c DIR``: a trained pursuer or evader as dependency-free C99 for the Crazyflie.

Writes skyduel_policy.h/.c (the weights, the observation normalization, the deterministic actor and the
action mapping to body rates and thrust; entry point skyduel_policy_act(obs[24], action[4])),
skyduel_observation.h/.c (the observation builder) and skyduel_policy.json. With --firmware-app DIR is a
Crazyflie out-of-tree app (Makefile, Kbuild, app-config, src/) that flies the policy onboard; see
docs/how-to/onboard.md. --check compiles the files with the host C compiler (-std=c99 -Wall -Wextra
-Werror -O2) and, when arm-none-eabi-gcc is installed, for the Cortex-M4F with its flash and RAM footprint.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from skyduel.cli._help import plain

__all__ = ["add_parser", "run"]

EXAMPLE = "  skyduel export runs/p0/policy.pt --c build/p0 --firmware-app --check"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``export`` verb."""
    parser = subparsers.add_parser("export", help="export a policy to C for onboard flight on a Crazyflie",
                                   description=plain(__doc__), epilog=f"example:\n{EXAMPLE}",
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", metavar="POLICY", help="policy.pt of a pursuer or evader (or its folder)")
    parser.add_argument("--c", required=True, type=Path, metavar="DIR", dest="directory",
                        help="folder for the C files")
    parser.add_argument("--firmware-app", action="store_true",
                        help="write the Crazyflie out-of-tree app around the C files (they go to DIR/src)")
    parser.add_argument("--check", action="store_true",
                        help="compile for the host and, if arm-none-eabi-gcc is installed, the Cortex-M4F")
    parser.set_defaults(handler=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Export, then optionally compile and print the footprint."""
    import torch

    from skyduel.hardware.firmware_app import export_firmware_app
    from skyduel.oracles.ppo import load_policy
    from skyduel.oracles.ppo.c_export import export_c

    torch.set_num_threads(1)
    policy = load_policy(args.policy)
    export = export_firmware_app if args.firmware_app else export_c
    written = export(policy, args.directory)
    for path in written:
        print(f"wrote {path}")
    if args.check:
        from skyduel.oracles.ppo.c_footprint import cortex_m4_footprint, format_footprint
        from skyduel.oracles.ppo.c_policy import compile_c_policy

        library = compile_c_policy(args.directory, args.directory / "host-build")  # build/: the firmware's
        print(f"host: compiled with -std=c99 -Wall -Wextra -Werror -O2 -> {library}")
        footprint = cortex_m4_footprint(args.directory)
        print(format_footprint(footprint) if footprint else "cortex-m4f: arm-none-eabi-gcc not installed, "
              "skipped")
        if footprint:
            (args.directory / "footprint.json").write_text(json.dumps(footprint, indent=2) + "\n")
    return 0
