"""PursuitEvasionEnv: capture, boundaries, timeout, observations, final_obs, statistics, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.dynamics import QuadrotorSim, QuadrotorState, Randomization
from skyduel.game import GameConfig, Outcome, observe, quaternion_from_euler
from skyduel.game.env import PursuitEvasionEnv
from tests.game.helpers import PARAMS, build_states, hover_actions, unpack

CONFIG = GameConfig()


def _placed_env(pursuer: QuadrotorState, evader: QuadrotorState, seed: int = 0) -> PursuitEvasionEnv:
    """An evaluation-condition env (nominal parameters) whose games start from the given states."""
    env = PursuitEvasionEnv(pursuer.num_drones, seed=seed, condition="evaluation")
    env.reset(options={"states": {"pursuer": pursuer, "evader": evader}})
    return env


def _regularizer(final_obs: np.ndarray, actions: np.ndarray, out_of_bounds: np.ndarray) -> np.ndarray:
    """r_reg of the first step of an episode (previous body-rate action zero), from the observations."""
    omega = unpack(final_obs)["omega"]
    return (-CONFIG.kappa_br * (omega**2).sum(1) - CONFIG.kappa_sm * np.linalg.norm(actions[:, :3], axis=1)
            - CONFIG.kappa_b * out_of_bounds)


def test_capture_terminates_with_the_bonus_scaled_by_beta() -> None:
    # Game 0 closes at ~4 m/s (above v_safe), game 1 at ~1 m/s; both start just outside r_c.
    pursuer = build_states([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]], [[4.0, 0, 0], [1.0, 0, 0]])
    evader = build_states([[0.17, 0.0, 1.0], [1.11, 0.0, 1.0]])
    env = _placed_env(pursuer, evader)
    actions = hover_actions(2, rates=(0.2, -0.1, 0.3))
    obs, rewards, terminated, truncated, info = env.step({"pursuer": actions, "evader": actions})
    np.testing.assert_array_equal(terminated, [True, True])
    np.testing.assert_array_equal(truncated, [False, False])
    np.testing.assert_array_equal(info["outcome"], [Outcome.CAPTURE, Outcome.CAPTURE])
    final = {role: unpack(info["final_obs"][role]) for role in ("pursuer", "evader")}
    assert (final["pursuer"]["distance"] <= CONFIG.capture_radius).all()
    v_close = final["pursuer"]["closing_speed"]
    assert v_close[0] > 3.0 and 0.5 < v_close[1] < CONFIG.v_safe
    beta = np.exp(-CONFIG.alpha_close * np.maximum(0.0, v_close - CONFIG.v_safe))
    assert beta[0] < 0.05 and beta[1] == 1.0
    initial_distance = np.array([0.17, 0.11])
    reg_p = _regularizer(info["final_obs"]["pursuer"], actions, np.zeros(2))
    reg_e = _regularizer(info["final_obs"]["evader"], actions, np.zeros(2))
    expected_p = (CONFIG.kappa_c * beta + CONFIG.kappa_app * (initial_distance - final["pursuer"]["distance"])
                  + reg_p)
    np.testing.assert_allclose(rewards["pursuer"], expected_p, rtol=1e-4, atol=1e-5)
    expected_e = CONFIG.kappa_s - CONFIG.kappa_c + reg_e
    np.testing.assert_allclose(rewards["evader"], expected_e, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(info["episode"]["capture_closing_speed"], v_close, rtol=1e-4)
    np.testing.assert_array_equal(info["episode"]["index"], [0, 1])
    # The games restarted in the same step: the returned observations are evaluation spawns.
    start = unpack(obs["pursuer"])["position"]
    assert (np.linalg.norm(start - [0.0, -1.5, 1.0], axis=1) <= 0.1 + 1e-5).all()


def test_wall_crossing_truncates_and_penalizes_only_the_violator() -> None:
    # Game 0: pursuer through x = 2; game 1: evader through the floor; game 2: both leave (ceiling and
    # y = -2.5); game 3: capture while the evader leaves through the ceiling.
    pursuer = build_states([[1.99, 0.0, 1.0], [0.0, -1.0, 1.0], [0.0, 0.0, 1.99], [0.0, 1.0, 1.93]],
                           [[2.0, 0, 0], [0, 0, 0], [0, 0, 2.0], [0, 0, 2.0]])
    evader = build_states([[0.0, 1.0, 1.0], [0.0, 1.0, 0.01], [0.0, -2.49, 1.0], [0.0, 1.0, 1.99]],
                          [[0, 0, 0], [0, 0, -2.0], [0, -2.0, 0], [0, 0, 2.0]])
    env = _placed_env(pursuer, evader)
    actions = hover_actions(4)
    _, rewards, terminated, truncated, info = env.step({"pursuer": actions, "evader": actions})
    np.testing.assert_array_equal(info["outcome"], [Outcome.PURSUER_OOB, Outcome.EVADER_OOB,
                                                    Outcome.PURSUER_OOB, Outcome.CAPTURE])
    np.testing.assert_array_equal(terminated, [False, False, False, True])
    np.testing.assert_array_equal(truncated, [True, True, True, False])
    pursuer_out = np.array([1.0, 0.0, 1.0, 0.0])
    evader_out = np.array([0.0, 1.0, 1.0, 1.0])
    final_p, final_e = unpack(info["final_obs"]["pursuer"]), unpack(info["final_obs"]["evader"])
    captured = np.array([0.0, 0.0, 0.0, 1.0])
    approach = CONFIG.kappa_app * (np.linalg.norm(evader.pos - pursuer.pos, axis=1) - final_p["distance"])
    beta = np.exp(-CONFIG.alpha_close * np.maximum(0.0, final_p["closing_speed"] - CONFIG.v_safe))
    expected_p = (CONFIG.kappa_c * captured * beta + approach
                  + _regularizer(info["final_obs"]["pursuer"], actions, pursuer_out))
    expected_e = (CONFIG.kappa_s - CONFIG.kappa_c * captured
                  + _regularizer(info["final_obs"]["evader"], actions, evader_out))
    np.testing.assert_allclose(rewards["pursuer"], expected_p, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(rewards["evader"], expected_e, rtol=1e-4, atol=1e-5)
    assert rewards["pursuer"][1] > -1.0 and rewards["evader"][0] > -1.0  # no penalty for the other agent
    assert final_e["position"][1, 2] < 0.0 and final_p["position"][0, 0] > 2.0


def test_timeout_at_ten_seconds_is_an_escape() -> None:
    env = _placed_env(build_states([[0.0, -1.5, 1.0]]), build_states([[0.0, 1.5, 1.0]]))
    actions = hover_actions(1)
    for step in range(1, CONFIG.horizon_steps + 1):
        _, _, terminated, truncated, info = env.step({"pursuer": actions, "evader": actions})
        if step < CONFIG.horizon_steps:
            assert info["outcome"][0] == Outcome.RUNNING and not truncated[0], f"ended early at step {step}"
    assert info["outcome"][0] == Outcome.ESCAPE and truncated[0] and not terminated[0]
    assert info["episode"]["length"][0] == 500 and info["episode"]["duration"][0] == pytest.approx(10.0)
    assert info["episode"]["evader_return"][0] == pytest.approx(500 * CONFIG.kappa_s, rel=1e-4)


def test_observations_match_observe_for_tilted_yawed_drones() -> None:
    rng = np.random.default_rng(2)
    pursuer = build_states(rng.uniform([-1, -1, 0], [1, 1, 2], (8, 3)), rng.normal(0, 0.5, (8, 3)))
    evader = build_states(rng.uniform([-1, -1, 0], [1, 1, 2], (8, 3)), rng.normal(0, 0.5, (8, 3)))
    for state in (pursuer, evader):
        state.quat[:] = quaternion_from_euler(rng.uniform(-0.5, 0.5, 8), rng.uniform(-0.5, 0.5, 8),
                                              rng.uniform(-np.pi, np.pi, 8))
        state.omega[:] = rng.normal(0, 1, (8, 3))
    env = PursuitEvasionEnv(8, seed=0, condition="evaluation")
    obs, _ = env.reset(options={"states": {"pursuer": pursuer, "evader": evader}})
    np.testing.assert_allclose(obs["pursuer"], observe(pursuer, evader), atol=1e-6)
    np.testing.assert_allclose(obs["evader"], observe(evader, pursuer), atol=1e-6)
    actions = hover_actions(8, rates=(0.3, 0.0, -0.2))
    obs, _, _, _, info = env.step({"pursuer": actions, "evader": actions})
    live = env.sim.state.to_numpy()
    running = info["outcome"] == Outcome.RUNNING
    assert running.sum() >= 6
    np.testing.assert_allclose(obs["pursuer"][running], observe(live[:8], live[8:])[running], atol=1e-6)
    np.testing.assert_allclose(obs["evader"][running], observe(live[8:], live[:8])[running], atol=1e-6)


def test_final_obs_is_the_last_observation_before_the_reset() -> None:
    pursuer = build_states([[1.95, 0.0, 1.0], [0.0, -1.0, 1.0]], [[4.0, 0, 0], [0, 0, 0]])
    evader = build_states([[0.0, 1.0, 1.0], [0.0, 1.0, 1.0]])
    env = _placed_env(pursuer, evader)
    twin = QuadrotorSim(4, PARAMS)  # same physics, no autoreset: its state after the step is the last one
    twin.reset(None, QuadrotorState.concatenate([pursuer, evader]))
    actions = hover_actions(2, rates=(0.1, 0.2, 0.0))
    obs, _, _, truncated, info = env.step({"pursuer": actions, "evader": actions})
    twin.step(np.concatenate([actions, actions]))
    last = twin.state.to_numpy()
    np.testing.assert_array_equal(truncated, [True, False])
    np.testing.assert_allclose(info["final_obs"]["pursuer"], observe(last[:2], last[2:]), atol=1e-6)
    np.testing.assert_allclose(info["final_obs"]["evader"], observe(last[2:], last[:2]), atol=1e-6)
    np.testing.assert_array_equal(info["final_obs"]["pursuer"][1], obs["pursuer"][1])
    assert not np.allclose(info["final_obs"]["pursuer"][0], obs["pursuer"][0])


def test_episode_statistics_of_a_constructed_episode() -> None:
    # Game 0: the pursuer flies at the evader and captures it after a few steps; game 1 keeps running.
    pursuer = build_states([[0.0, -0.6, 1.0], [0.0, -1.5, 1.0]], [[0.0, 2.5, 0.0], [0, 0, 0]])
    evader = build_states([[0.0, 0.0, 1.0], [0.0, 1.5, 1.0]])
    env = _placed_env(pursuer, evader)
    actions_p, actions_e = hover_actions(2), hover_actions(2, rates=(0.0, 0.0, 0.5))
    distances = [0.6]
    speeds_p, speeds_e, rates_p, rates_e, returns = [], [], [], [], np.zeros(2)
    for _ in range(100):
        _, rewards, _, _, info = env.step({"pursuer": actions_p, "evader": actions_e})
        final_p, final_e = unpack(info["final_obs"]["pursuer"][:1]), unpack(info["final_obs"]["evader"][:1])
        distances.append(final_p["distance"][0])
        speeds_p.append(final_p["speed"][0])
        speeds_e.append(final_e["speed"][0])
        rates_p.append(np.linalg.norm(final_p["omega"][0]))
        rates_e.append(np.linalg.norm(final_e["omega"][0]))
        returns += [rewards["pursuer"][0], rewards["evader"][0]]
        if info["outcome"][0] != Outcome.RUNNING:
            break
    episode = info["episode"]
    assert info["outcome"][0] == Outcome.CAPTURE and 5 <= len(speeds_p) < 30
    np.testing.assert_array_equal(episode["index"], [0])
    assert episode["length"][0] == len(speeds_p)
    assert episode["duration"][0] == pytest.approx(len(speeds_p) * 0.02)
    assert episode["min_distance"][0] == pytest.approx(min(distances), abs=1e-5)
    assert episode["capture_closing_speed"][0] == pytest.approx(final_p["closing_speed"][0], rel=1e-4)
    expected = {"pursuer_mean_speed": np.mean(speeds_p), "pursuer_max_speed": np.max(speeds_p),
                "evader_mean_speed": np.mean(speeds_e), "evader_max_speed": np.max(speeds_e),
                "pursuer_mean_body_rate": np.mean(rates_p), "pursuer_max_body_rate": np.max(rates_p),
                "evader_mean_body_rate": np.mean(rates_e), "evader_max_body_rate": np.max(rates_e),
                "pursuer_return": returns[0], "evader_return": returns[1]}
    for key, value in expected.items():
        assert episode[key][0] == pytest.approx(value, rel=1e-4, abs=1e-5), key
    assert episode["evader_mean_body_rate"][0] > 0.3  # the yaw-rate command shows up
    assert episode["outcome"][0] == Outcome.CAPTURE


def test_bad_actions_raise_value_errors_naming_role_and_shape() -> None:
    hover = hover_actions(2)
    env = PursuitEvasionEnv(2, seed=0)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step({"pursuer": hover, "evader": hover})
    env.reset()
    bad = hover.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"actions\['evader'\] \(shape \(2, 4\)\) contains NaN"):
        env.step({"pursuer": hover, "evader": bad})
    with pytest.raises(ValueError, match=r"actions\['pursuer'\] must have shape \(2, 4\), got \(2, 3\)"):
        env.step({"pursuer": hover[:, :3], "evader": hover})
    with pytest.raises(ValueError, match="exactly 'pursuer' and 'evader'"):
        env.step({"pursuer": hover})
    with pytest.raises(ValueError, match="unknown options"):
        env.reset(options={"state": {}})
    with pytest.raises(ValueError, match="3 rows, expected 2"):
        env.reset(options={"states": {"pursuer": build_states(np.ones((3, 3))),
                                      "evader": build_states(np.ones((3, 3)))}})
    with pytest.raises(ValueError, match="num_envs"):
        PursuitEvasionEnv(0)
    with pytest.raises(ValueError, match="condition"):
        PursuitEvasionEnv(2, condition="eval")


def test_a_nan_in_the_physics_ends_only_that_game() -> None:
    hover = hover_actions(2)
    pursuer = build_states([[0.0, -1.0, 1.0], [0.0, -1.0, 1.0]])
    pursuer.omega[0] = 1e20  # overflows the gyroscopic term in float32 -> inf/NaN in the state
    env = _placed_env(pursuer, build_states([[0.0, 1.0, 1.0], [0.0, 1.0, 1.0]]))
    with np.errstate(all="ignore"):
        obs, rewards, _, truncated, info = env.step({"pursuer": hover, "evader": hover})
    np.testing.assert_array_equal(info["nan_reset"], [True, False])
    np.testing.assert_array_equal(info["outcome"], [Outcome.PURSUER_OOB, Outcome.RUNNING])
    np.testing.assert_array_equal(truncated, [True, False])
    assert rewards["pursuer"][0] == pytest.approx(-CONFIG.kappa_b)
    for values in (*obs.values(), *rewards.values(), *info["final_obs"].values(),
                   *(v for k, v in info["episode"].items() if k != "capture_closing_speed")):
        assert np.isfinite(np.asarray(values, dtype=np.float64)).all()
    obs, *_ = env.step({"pursuer": hover, "evader": hover})
    assert np.isfinite(obs["pursuer"]).all() and np.isfinite(env.sim.state.pos).all()


def test_training_condition_randomizes_and_spawns_at_each_drones_hover_speed() -> None:
    env = PursuitEvasionEnv(64, seed=3, condition="training")
    env.reset()
    multipliers = env.sim.multipliers
    assert multipliers.mass.std() > 0.01 and multipliers.mass.min() >= 0.9 and multipliers.mass.max() <= 1.1
    rotor = np.asarray(env.sim.state.rotor)
    expected = PARAMS.hover_rotor_speed * np.sqrt(multipliers.mass / multipliers.k_eta)
    np.testing.assert_allclose(rotor, np.repeat(expected[:, None], 4, axis=1), rtol=1e-5)
    evaluation = PursuitEvasionEnv(8, seed=3, condition="evaluation")
    evaluation.reset()
    assert (evaluation.sim.multipliers.mass == 1.0).all()


def test_reset_is_reproducible_and_accepts_multipliers() -> None:
    first, _ = PursuitEvasionEnv(16, seed=5).reset()
    second, _ = PursuitEvasionEnv(16, seed=99).reset(seed=5)
    np.testing.assert_array_equal(first["pursuer"], second["pursuer"])
    env = PursuitEvasionEnv(4, seed=0, condition="evaluation")
    given = Randomization.paper().sample(4, np.random.default_rng(1))
    nominal = Randomization.none().sample(4, np.random.default_rng(1))
    env.reset(options={"multipliers": {"pursuer": given, "evader": nominal}})
    np.testing.assert_allclose(env.sim.multipliers.mass[:4], given.mass)
    assert (env.sim.multipliers.mass[4:] == 1.0).all()


def test_torch_backend_matches_numpy() -> None:
    torch = pytest.importorskip("torch")
    results = {}
    for backend in ("numpy", "torch"):
        env = PursuitEvasionEnv(6, seed=11, backend=backend, condition="training")
        env.reset()
        actions = hover_actions(6, rates=(0.2, -0.3, 0.1))
        if backend == "torch":
            actions = torch.from_numpy(actions)
        for _ in range(20):
            obs, rewards, _, _, info = env.step({"pursuer": actions, "evader": actions})
        results[backend] = (np.asarray(obs["pursuer"]), np.asarray(rewards["evader"]),
                            np.asarray(info["outcome"]))
    for numpy_value, torch_value in zip(results["numpy"], results["torch"], strict=True):
        np.testing.assert_allclose(torch_value, numpy_value, rtol=1e-4, atol=1e-4)
