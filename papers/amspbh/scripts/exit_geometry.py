"""Where and when a drone leaves the arena: for one pursuer against one evader, which face each flight out
crosses, at what time of the game, and how fast the drone was flying.

    python papers/amspbh/scripts/exit_geometry.py RUN PURSUER EVADER [--games 256]
        [--condition evaluation|training] [--seed 0] [--json]

PURSUER and EVADER are resolved as ``skyduel replay`` resolves them in a run directory: a member name
(``P-gen02``), ``final``, ``agent`` (the deployable agent), a handcrafted name (``frpn``, ``wall_runner``)
or a path. The games are the matchup engine's (``skyduel.game.play_first_episodes``), seeded as the
scorecard seeds them, so the outcome counts equal ``skyduel scorecard``'s for the same games, seed and
condition. A game's last recorded position is one policy step (20 ms) before its outcome; its face is the
arena face nearest to that position (x-/x+/y-/y+ the walls, z- the floor, z+ the ceiling), its speed
``|v|`` there.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from skyduel.game.outcome import OUTCOME_NAMES, OWN_OUT_OF_BOUNDS
from skyduel.policy import Role

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")


def nearest_faces(positions: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The arena face nearest to each position (N, 3), by name."""
    distances = np.concatenate([positions - low, high - positions], axis=1)  # x-, y-, z-, x+, y+, z+
    order = np.array([0, 3, 1, 4, 2, 5])  # to FACES' order
    return np.asarray(FACES)[np.argmin(distances[:, order], axis=1)]


def exits(run: Path, pursuer: str, evader: str, games: int, condition: str, seed: int) -> dict[str, Any]:
    """Play the games; return the outcome counts and, per role, its flights out by face, time and speed."""
    from skyduel.game import Matchup, play_first_episodes, pursuit_evasion_setup
    from skyduel.replay import run_game_config, run_member
    from skyduel.scorecard import resolve_policy

    config = run_game_config(run)
    specs = {"pursuer": run_member(run, pursuer, "pursuer"), "evader": run_member(run, evader, "evader")}
    policies = {"pursuer": resolve_policy(specs["pursuer"], "pursuer", games, config, seed),
                "evader": resolve_policy(specs["evader"], "evader", games, config, seed + 1)}
    names = (str(policies["pursuer"].name), str(policies["evader"].name))
    factory, initial = pursuit_evasion_setup(config, condition)

    def state(env: Any) -> np.ndarray:
        numpy_state = env.sim.state.to_numpy()
        return np.concatenate([numpy_state.pos, numpy_state.vel], axis=-1).astype(np.float64)

    played = play_first_episodes(factory, dict(zip(names, policies.values(), strict=True)),
                                 [Matchup(*names, games)], seed=seed, initial_conditions=initial, trace=state)
    lengths = played.statistics["length"].astype(int)
    steps = np.clip(lengths - 1, 0, None)
    index = np.arange(games)
    # The simulator stacks the drones pursuers first, then evaders: (T, 2 x games, 6).
    last = np.stack([played.trace[steps, index], played.trace[steps, games + index]], axis=1)
    low, high = np.asarray(config.arena_low), np.asarray(config.arena_high)
    result: dict[str, Any] = {"pursuer": names[0], "evader": names[1], "games": games, "condition": condition,
                              "outcomes": {name: int((played.outcome == code).sum())
                                           for code, name in OUTCOME_NAMES.items() if code}}
    for drone, role in enumerate((Role.PURSUER, Role.EVADER)):
        out = played.outcome == int(OWN_OUT_OF_BOUNDS[role])
        faces = nearest_faces(last[out, drone, :3], low, high)
        seconds = lengths[out] * config.dt
        speeds = np.linalg.norm(last[out, drone, 3:], axis=1)
        any_out = bool(out.any())
        result[f"{role.value}_exits"] = {
            "count": int(out.sum()),
            "faces": {face: int((faces == face).sum()) for face in FACES if (faces == face).any()},
            "seconds_p10_p50_p90": np.percentile(seconds, [10, 50, 90]).round(2).tolist() if any_out else [],
            "speed_median": round(float(np.median(speeds)), 2) if any_out else None}
    return result


def describe(result: dict[str, Any]) -> str:
    """The result as a few plain lines."""
    lines = [f"{result['pursuer']} vs {result['evader']}, {result['games']} games ({result['condition']}): "
             + ", ".join(f"{name} {count}" for name, count in result["outcomes"].items())]
    for role in ("pursuer", "evader"):
        exit_record = result[f"{role}_exits"]
        if exit_record["count"]:
            faces = ", ".join(f"{face} {count}" for face, count in exit_record["faces"].items())
            p10, p50, p90 = exit_record["seconds_p10_p50_p90"]
            lines.append(f"  {role} flights out {exit_record['count']}: faces {faces}; at {p10:.2f} / "
                         f"{p50:.2f} / {p90:.2f} s (10th / 50th / 90th percentile); speed "
                         f"{exit_record['speed_median']:.2f} m/s (median)")
    return "\n".join(lines)


def main() -> int:
    """Play the games and print where the flights out happen."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="run directory")
    parser.add_argument("pursuer")
    parser.add_argument("evader")
    parser.add_argument("--games", type=int, default=256)
    parser.add_argument("--condition", choices=("evaluation", "training"), default="evaluation")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    args = parser.parse_args()
    result = exits(args.run, args.pursuer, args.evader, args.games, args.condition, args.seed)
    print(json.dumps(result, indent=1) if args.json else describe(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
