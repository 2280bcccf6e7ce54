"""``QuadrotorSim`` contract and ``Randomization``: live state, masked resets, per-drone parameters."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from skyduel.dynamics import (
    GRAVITY,
    ParameterMultipliers,
    QuadrotorParams,
    QuadrotorSim,
    QuadrotorState,
    Randomization,
)
from skyduel.errors import ConfigError


def test_paper_ranges_are_table_one_and_samples_stay_inside() -> None:
    randomization = Randomization.paper()
    assert randomization.mass == (0.9, 1.1)
    assert randomization.aero_drag == (0.5, 2.0)
    assert randomization.rate_kd == (0.7, 1.2)
    samples = randomization.sample(2000, np.random.default_rng(0))
    for field in dataclasses.fields(Randomization):
        low, high = getattr(randomization, field.name)
        values = getattr(samples, field.name)
        assert values.min() >= low and values.max() <= high, field.name
        assert values.max() - values.min() > 0.9 * (high - low), field.name
    assert samples.inertia.shape == (2000, 3) and samples.mass.shape == (2000,)


def test_sampling_is_reproducible_and_none_is_nominal() -> None:
    a = Randomization.paper().sample(5, np.random.default_rng(4))
    b = Randomization.paper().sample(5, np.random.default_rng(4))
    np.testing.assert_array_equal(a.rate_kp, b.rate_kp)
    ones = Randomization.none().sample(5, np.random.default_rng(4))
    assert not Randomization.none().enabled
    np.testing.assert_array_equal(ones.inertia, 1.0)


def test_bad_ranges_and_multipliers_are_rejected() -> None:
    with pytest.raises(ConfigError, match=r"randomization\.mass"):
        Randomization(mass=(1.2, 0.8))
    with pytest.raises(ValueError, match=r"inertia must have shape \(N, 3\)"):
        ParameterMultipliers(**{**vars(ParameterMultipliers.ones(2)), "inertia": np.ones(2)})


def test_state_is_live_and_reset_touches_only_the_masked_drones(params: QuadrotorParams) -> None:
    sim = QuadrotorSim(5, params)
    live = sim.state
    hover = np.zeros((5, 4), dtype=np.float32)
    hover[:, 3] = 2.0 * params.mass * GRAVITY / params.thrust_max - 1.0
    hover[:, 3] += 0.2
    sim.step(hover)
    assert live.vel[0, 2] > 0  # the same object sees the step
    before = sim.state.copy()
    mask = np.array([False, True, False, True, False])
    new = QuadrotorState.at_rest(np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]), 100.0)
    sim.reset(mask, new)
    np.testing.assert_array_equal(sim.state.pos[mask], new.pos)
    np.testing.assert_array_equal(sim.state.rotor[mask], new.rotor)
    np.testing.assert_array_equal(sim.state.vel[~mask], before.vel[~mask])
    with pytest.raises(ValueError, match="selects 2"):
        sim.reset(mask, QuadrotorState.at_rest(np.zeros((3, 3))))


def test_randomized_drones_get_their_own_parameters_and_new_ones_on_reset(params: QuadrotorParams) -> None:
    sim = QuadrotorSim(4, params, randomization=Randomization.paper(), seed=11)
    first = sim.multipliers
    assert len(set(first.mass.tolist())) == 4
    mask = np.array([True, False, False, True])
    sim.reset(mask, QuadrotorState.at_rest(np.zeros((2, 3))))
    assert not np.allclose(sim.multipliers.mass[mask], first.mass[mask])
    np.testing.assert_array_equal(sim.multipliers.mass[~mask], first.mass[~mask])
    given = Randomization.paper().sample(2, np.random.default_rng(0))
    sim.reset(mask, QuadrotorState.at_rest(np.zeros((2, 3))), given)
    np.testing.assert_array_equal(sim.multipliers.k_eta[mask], given.k_eta)


def test_a_heavier_drone_sinks_under_the_nominal_hover_thrust(params: QuadrotorParams) -> None:
    sim = QuadrotorSim(2, params)
    ones = ParameterMultipliers.ones(2)
    heavy = ParameterMultipliers(**{**vars(ones), "mass": np.array([1.0, 1.1])})
    sim.reset(None, QuadrotorState.at_rest(np.zeros((2, 3)), params.hover_rotor_speed), heavy)
    actions = np.zeros((2, 4), dtype=np.float32)
    actions[:, 3] = 2.0 * params.mass * GRAVITY / params.thrust_max - 1.0
    for _ in range(25):
        sim.step(actions)
    assert abs(sim.state.pos[0, 2]) < 1e-3
    # Sinks at g (1 - 1/1.1), a little less because of the drag.
    assert sim.state.pos[1, 2] == pytest.approx(-GRAVITY * (1 - 1 / 1.1) * 0.5**2 / 2, rel=0.05)


def test_torch_sim_accepts_torch_masks_and_numpy_states() -> None:
    sim = QuadrotorSim(3, backend="torch")
    sim.reset(torch.tensor([True, False, True]), QuadrotorState.at_rest(np.ones((2, 3))))
    assert sim.state.pos[:, 0].tolist() == [1.0, 0.0, 1.0]
    state = sim.step(torch.zeros(3, 4))
    assert isinstance(state.pos, torch.Tensor)


def test_bad_constructor_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="multiple of policy_hz"):
        QuadrotorSim(2, physics_hz=500, policy_hz=30)
    with pytest.raises(ValueError, match="num_drones"):
        QuadrotorSim(0)


def test_randomization_and_params_round_trip_through_the_config_layer(tmp_path: Path) -> None:
    from skyduel.config import from_dict, load_toml, save_toml, to_dict

    assert from_dict(Randomization, to_dict(Randomization.paper())) == Randomization.paper()
    params = QuadrotorParams.crazyflie_brushless()
    save_toml(params, tmp_path / "params.toml")
    assert load_toml(QuadrotorParams, tmp_path / "params.toml") == params


def test_chunked_stepping_equals_one_chunk() -> None:
    rng = np.random.default_rng(5)
    sims = [QuadrotorSim(10, randomization=Randomization.paper(), seed=2, chunk=chunk) for chunk in (3, 10)]
    for _ in range(20):
        actions = rng.uniform(-1, 1, (10, 4))
        for sim in sims:
            sim.step(actions)
    for name in QuadrotorState.FIELDS:
        np.testing.assert_array_equal(getattr(sims[0].state, name), getattr(sims[1].state, name))
