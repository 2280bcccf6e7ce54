"""End-to-end simulated trials: the runner, the pure-simulator comparison, the summary table and the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.game import Outcome
from skyduel.hardware.reference import simulate_engagement
from skyduel.hardware.runner import ABORTED, REFUSED, classify_outcome
from skyduel.hardware.safety import SafetyConfig
from skyduel.hardware.session import MocapNoise, resolve_policy
from skyduel.hardware.sim_link import FirmwareConfig
from skyduel.hardware.summary import SUMMARY_COLUMNS, trials_summary
from skyduel.hardware.trial_log import read_trial_log

# One policy step is 20 ms. Even with ideal sensing the hardware path acts on a filtered estimate between
# 100 Hz frames, and FRPN's strongly oscillating attitude loop (it oscillates in the pure simulator too)
# amplifies small differences; with realistic sensing (5 ms motion-capture and 4 ms radio latency,
# 1 mm / 0.5 deg noise, drops) the capture time spreads further. These handcrafted and untrained
# policies do not amplify rounding the way a trained network does: over 6 (ideal) and 12 (realistic)
# sensing seeds the largest difference measured here was 7 and 22 steps, the untrained PPO actor's 0, so
# the tolerances keep a factor of two for other machines. A trained pursuer's capture time is chaotic and
# is not compared (see TRAINED_CAPTURES_NEEDED).
IDEAL_STEP_TOLERANCE = 15  # policy steps (0.3 s)
STEP_TOLERANCE = 50  # policy steps (1.0 s)


def _compare_with_pure_simulator(session, make_pursuer, make_evader, trials: int, game) -> list[tuple]:
    """Fly ``trials`` simulated hardware trials and replay each engagement in the pure simulator."""
    pairs = []
    for index in range(trials):
        result = session.runner.run_trial(make_pursuer(), make_evader(), index,
                                          np.random.default_rng(100 + index))
        if result.outcome in (ABORTED, REFUSED):
            pairs.append((result, None, None))
            continue
        outcome, steps = simulate_engagement(make_pursuer(), make_evader(), result.start_states,
                                             result.policy_seed, game)
        pairs.append((result, outcome, steps))
    return pairs


def test_with_ideal_sensing_the_trial_replays_the_pure_simulator(session_factory, game):
    ideal = MocapNoise(position_noise=1e-6, attitude_noise_deg=1e-4, latency=0.0, jitter=0.0,
                       drop_probability=0.0)
    session = session_factory(seed=3, mocap=ideal, firmware=FirmwareConfig(latency=0.0))
    pairs = _compare_with_pure_simulator(session, lambda: resolve_policy("frpn", "pursuer", game),
                                         lambda: resolve_policy("hover", "evader", game), 1, game)
    (result, outcome, steps), = pairs
    assert outcome is not None, result.events
    assert result.outcome == outcome.name
    assert abs(result.steps - steps) <= IDEAL_STEP_TOLERANCE


def test_frpn_vs_hover_matches_the_pure_simulator(session_factory, game):
    session = session_factory(seed=3)
    pairs = _compare_with_pure_simulator(session, lambda: resolve_policy("frpn", "pursuer", game),
                                         lambda: resolve_policy("hover", "evader", game), 2, game)
    compared = [(r, o, s) for r, o, s in pairs if o is not None]
    assert compared, f"every trial was aborted: {[r.events for r, _, _ in pairs]}"
    for result, outcome, steps in compared:
        assert result.outcome == outcome.name, (result.outcome, outcome, result.steps, steps)
        assert abs(result.steps - steps) <= STEP_TOLERANCE


def test_learned_policy_vs_trajectory_evader_matches_the_pure_simulator(session_factory, game, tmp_path):
    torch = pytest.importorskip("torch")
    from skyduel.oracles.ppo import PPO, preset, save_agent

    torch.set_num_threads(1)
    agent = PPO(24, 4, preset("cpu"), seed=0)  # an untrained actor: the point is the plumbing, not skill
    save_agent(tmp_path / "policy.pt", agent, "pursuer", name="untrained")
    # Look-ahead off: the game's rule (not the safety layer) should end a drifting learner's trial here.
    session = session_factory(seed=5, safety=SafetyConfig(lookahead=0.0))
    path = str(tmp_path / "policy.pt")
    pairs = _compare_with_pure_simulator(session, lambda: resolve_policy(path, "pursuer"),
                                         lambda: resolve_policy("circle", "evader", game, seed=1), 1, game)
    (result, outcome, steps), = pairs
    assert outcome is not None, result.events
    assert result.outcome == outcome.name
    assert abs(result.steps - steps) <= STEP_TOLERANCE


TRAINED_PURSUER = str(Path(__file__).parent / "data" / "quick_pursuer.pt")
TRAINED_TRIALS = 3
# Captures needed in TRAINED_TRIALS trials, in each path. A trained network's trajectory is chaotic: float
# rounding that differs between machines (BLAS, CPU) changes capture times by 100+ steps (measured here
# over 12 sensing seeds: hover 85-168 steps, circle 87-355), so only outcomes are compared. Its capture
# rates in the pure simulator are 100% (hover) and 82% (circle) over 256 evaluation games
# (tests/hardware/data/README.md); the hardware path captured 12/12 hover and 11/12 circle evaders here
# (the 12th aborted by the safety layer's look-ahead). With per-trial capture probability p, P(fewer than
# 2 of 3) is 0.03% for hover (p >= 0.99) and P(none of 3) is 0.6% at circle's worst-case p = 0.82 (0.05%
# at the p = 0.92 measured here), while a broken path (no captures) fails both.
TRAINED_CAPTURES_NEEDED = {"hover": 2, "circle": 1}


@pytest.mark.parametrize("evader", ["hover", "circle"])
def test_trained_pursuer_captures_through_the_hardware_path_as_in_the_pure_simulator(session_factory, game,
                                                                                    evader):
    pytest.importorskip("torch")
    session = session_factory(seed=3)
    pairs = _compare_with_pure_simulator(session, lambda: resolve_policy(TRAINED_PURSUER, "pursuer"),
                                         lambda: resolve_policy(evader, "evader", game, seed=1),
                                         TRAINED_TRIALS, game)
    hardware = sum(result.outcome == Outcome.CAPTURE.name for result, _, _ in pairs)  # aborts count as misses
    simulator = sum(outcome is Outcome.CAPTURE for _, outcome, _ in pairs)
    details = [(result.outcome, result.steps, outcome, steps) for result, outcome, steps in pairs]
    needed = TRAINED_CAPTURES_NEEDED[evader]
    assert hardware >= needed and simulator >= needed, (evader, details)
    assert hardware >= simulator - 1, (evader, details)  # the hardware path loses at most one trial


def test_trial_log_has_the_documented_columns_and_phases(session_factory, game):
    session = session_factory()
    result = session.runner.run_trial(resolve_policy("frpn", "pursuer", game),
                                      resolve_policy("hover", "evader", game), 0)
    log = result.log
    assert {"preflight", "takeoff", "hover", "engage"} <= set(log["phase"])
    for column in ("time", "pursuer_raw_x", "evader_raw_qw", "pursuer_vx", "evader_wz", "pursuer_a3",
                   "pursuer_cmd_thrust", "distance", "v_close", "event", "trial_outcome"):
        assert column in log, column
    engaged = log[log["phase"] == "engage"]
    assert engaged["step"].tolist() == list(range(len(engaged)))
    assert np.all(np.diff(log["time"]) >= 0)
    assert log["trial_outcome"].iloc[0] == result.outcome
    # the estimate stays within centimetres of the raw motion capture while hovering
    hover = log[log["phase"] == "hover"].dropna(subset=["pursuer_raw_x", "pursuer_x"])
    assert np.abs(hover["pursuer_x"] - hover["pursuer_raw_x"]).max() < 0.03
    # landed at the end: the last rows are at the floor
    assert log["pursuer_z"].iloc[-1] < 0.05 and log["evader_z"].iloc[-1] < 0.05


def test_classify_outcome_follows_the_game_precedence(game):
    inside, far = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0])
    outside = np.array([0.0, 0.0, 2.5])
    assert classify_outcome(inside, inside + 0.05, 0, game) is Outcome.CAPTURE
    assert classify_outcome(outside, outside + 0.05, 0, game) is Outcome.CAPTURE
    assert classify_outcome(outside, outside + 1.0, 0, game) is Outcome.PURSUER_OOB
    assert classify_outcome(far, outside, 0, game) is Outcome.EVADER_OOB
    assert classify_outcome(inside, far, game.horizon_steps, game) is Outcome.ESCAPE
    assert classify_outcome(inside, far, game.horizon_steps - 1, game) is Outcome.RUNNING


def _synthetic_log(pursuer: str, evader: str, outcome: str, distances: list[float],
                   speed: float) -> pd.DataFrame:
    rows = len(distances)
    return pd.DataFrame({"pursuer": pursuer, "evader": evader, "phase": "engage", "trial_outcome": outcome,
                         "time": np.arange(rows) * 0.02, "distance": distances,
                         "v_close": np.linspace(0, 2, rows),
                         "pursuer_vx": speed, "pursuer_vy": 0.0, "pursuer_vz": 0.0,
                         "evader_vx": 0.0, "evader_vy": 0.0, "evader_vz": 0.0,
                         "pursuer_wx": 1.0, "pursuer_wy": 0.0, "pursuer_wz": 0.0,
                         "evader_wx": 0.0, "evader_wy": 0.0, "evader_wz": 0.0})


def test_trials_summary_columns_and_aggregation():
    logs = [_synthetic_log("ppo", "hover", "CAPTURE", [1.0, 0.5, 0.09], 2.0),
            _synthetic_log("ppo", "hover", "ESCAPE", [1.0, 0.8, 0.7, 0.9, 1.0], 1.0),
            _synthetic_log("frpn", "circle", "PURSUER_OOB", [2.0, 1.5], 3.0),
            _synthetic_log("frpn", "circle", "ABORTED", [2.0], 0.5)]
    table = trials_summary(logs)
    assert tuple(table.columns) == SUMMARY_COLUMNS
    first, second = table.iloc[0], table.iloc[1]
    assert (first["pursuer"], first["C"], first["E"], first["trials"]) == ("ppo", 1, 1, 2)
    assert first["T_avg"] == pytest.approx((0.04 + 0.08) / 2) and first["T_max"] == pytest.approx(0.08)
    assert first["dist_avg"] == pytest.approx((0.09 + 0.7) / 2) and first["dist_min"] == pytest.approx(0.09)
    assert first["vclose_C_max"] == pytest.approx(2.0) and first["vclose_C_avg"] == pytest.approx(1.0)
    assert first["vP_max"] == pytest.approx(2.0) and first["vP_avg"] == pytest.approx((3 * 2 + 5 * 1) / 8)
    assert (second["P-OOB"], second["aborted"]) == (1, 1)
    assert np.isnan(second["vclose_C_avg"])  # no capture in that matchup
    assert second["T_max"] == pytest.approx(0.02)  # the aborted trial has no game duration


def test_fly_cli_sim_writes_logs_and_summary(tmp_path, capsys):
    out = tmp_path / "flights"
    code = main(["fly", "--pursuer", "frpn", "--evader", "hover", "--sim", "--trials", "1",
                 "--out", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "Pre-flight checklist" in printed and "trial 0:" in printed
    log = read_trial_log(out / "trial_000.parquet")
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.columns) == list(SUMMARY_COLUMNS)
    assert pd.read_parquet(out / "summary.parquet").shape == summary.shape
    assert summary["trials"].iloc[0] == 1 and log["trial_outcome"].iloc[0] in printed


def test_fly_cli_rejects_incomplete_hardware_arguments(tmp_path, capsys):
    code = main(["fly", "--pursuer", "frpn", "--evader", "hover", "--uri-pursuer", "radio://0/80/2M/E7E7E7E701",
                 "--out", str(tmp_path)])
    assert code == 2
    assert "--uri-evader" in capsys.readouterr().err


def test_fly_cli_rejects_a_policy_in_the_wrong_role(tmp_path, capsys):
    code = main(["fly", "--pursuer", "hover", "--evader", "hover", "--sim", "--out", str(tmp_path)])
    assert code == 2
    assert "plays the evader" in capsys.readouterr().err


def test_consecutive_trials_keep_the_clock_grid(session_factory, game):
    session = session_factory()
    hold = resolve_policy("hover", "evader", game)
    session.fleet.set_battery("cf1", 3.6)  # refused trials are cheap: check the second starts on time
    session.poses.blackout("cf1", 0.0, 1.0)  # the first trial waits its whole preflight for tracking
    first = session.runner.run_trial(hold, hold, 0)
    end_of_first = session.clock.now()
    second = session.runner.run_trial(hold, hold, 1)
    assert first.outcome == second.outcome == REFUSED
    assert end_of_first >= 1.0
    assert session.clock.now() - end_of_first < 0.1  # its preflight only, not the first trial's ticks again
