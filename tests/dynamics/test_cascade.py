"""Cascaded position/velocity controller on the real simulator (50 Hz cascade over the 500 Hz rate PID)."""

from __future__ import annotations

import numpy as np
import pytest

from skyduel.dynamics import QuadrotorSim, QuadrotorState, Randomization, action_to_command
from skyduel.dynamics.cascade import CascadeController, CascadeGains, rotation_from_quaternion
from skyduel.dynamics.params import GRAVITY, QuadrotorParams
from skyduel.errors import ConfigError

POLICY_DT = 0.02


def _build_sim(count: int, randomization: Randomization | None = None, seed: int = 0,
               position: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> QuadrotorSim:
    """Drones at rest at ``position`` with hover rotor speed."""
    params = QuadrotorParams.crazyflie_brushless()
    sim = QuadrotorSim(count, params=params, randomization=randomization, seed=seed)
    start = QuadrotorState.at_rest(np.tile(position, (count, 1)), rotor_speed=params.hover_rotor_speed)
    sim.reset(np.ones(count, dtype=bool), start)
    return sim


def _rotation(sim: QuadrotorSim) -> np.ndarray:
    return rotation_from_quaternion(np.asarray(sim.state.quat, dtype=np.float64)).astype(np.float32)


def test_velocity_step_reaches_one_metre_per_second_within_one_second_without_overshoot() -> None:
    sim = _build_sim(1)
    controller = CascadeController()
    target = np.array([[1.0, 0.0, 0.0]], dtype=np.float32)
    speeds = []
    for _ in range(150):
        state = sim.state
        sim.step(controller.velocity_action(_rotation(sim), state.vel, target))
        speeds.append(float(sim.state.vel[0, 0]))
    speeds = np.array(speeds)
    times = POLICY_DT * np.arange(1, speeds.size + 1)
    assert (speeds >= 0.95).any(), "never reached 95% of the step"
    assert times[np.argmax(speeds >= 0.95)] <= 1.0
    assert speeds.max() < 1.2, f"overshoot {speeds.max() - 1:.0%}"
    assert abs(speeds[-1] - 1.0) < 0.02
    assert abs(float(sim.state.pos[0, 2]) - 1.0) < 0.05, "altitude lost during the step"


def test_hover_holds_within_two_centimetres_under_domain_randomization() -> None:
    count = 128
    sim = _build_sim(count, Randomization.paper(), seed=3)
    controller = CascadeController()
    target = np.tile(np.array([0.0, 0.0, 1.0], dtype=np.float32), (count, 1))
    errors = []
    for _ in range(500):
        state = sim.state
        sim.step(controller.position_action(_rotation(sim), state.pos, state.vel, target))
        errors.append(np.linalg.norm(np.asarray(sim.state.pos) - target, axis=1))
    errors = np.array(errors)
    # Starting at the nominal hover thrust, a drone whose k_eta is off by up to 20% sags or climbs until the
    # integrator has absorbed the error (~0.3 s); from 0.5 s on it must hold within 2 cm.
    assert errors[25:].max() < 0.02, f"worst hover error after 0.5 s {errors[25:].max():.3f} m"
    assert errors.max() < 0.03
    assert errors[100:].max() < 0.002


def test_position_step_settles_without_oscillation() -> None:
    sim = _build_sim(1)
    controller = CascadeController()
    target = np.array([[1.0, 0.5, 1.5]], dtype=np.float32)
    distance = []
    for _ in range(250):
        state = sim.state
        sim.step(controller.position_action(_rotation(sim), state.pos, state.vel, target))
        distance.append(float(np.linalg.norm(np.asarray(sim.state.pos) - target)))
    distance = np.array(distance)
    assert distance[-50:].max() < 0.01
    # Monotone approach apart from a small overshoot: no ringing through the target.
    assert (np.diff(distance[:150]) < 0.005).all()


def test_level_hover_command_is_weight_and_zero_rates() -> None:
    params = QuadrotorParams.crazyflie_brushless()
    controller = CascadeController(params)
    rotation = np.eye(3, dtype=np.float32)[None].repeat(4, axis=0)
    actions = controller.acceleration_action(rotation, np.zeros((4, 3), dtype=np.float32))
    omega_cmd, thrust_cmd = action_to_command(actions, params)
    np.testing.assert_allclose(omega_cmd, 0.0, atol=1e-6)
    np.testing.assert_allclose(thrust_cmd, params.mass * GRAVITY, rtol=1e-5)


def test_tilt_is_limited_and_rates_point_towards_the_desired_axis() -> None:
    gains = CascadeGains()
    controller = CascadeController(gains=gains)
    rotation = np.eye(3, dtype=np.float32)[None]
    # A huge +x acceleration asks for a nose-down... pitch about +y: positive pitch rate, capped tilt.
    actions = controller.acceleration_action(rotation, np.array([[100.0, 0.0, 0.0]], dtype=np.float32))
    omega_cmd, _ = action_to_command(actions, controller.params)
    assert omega_cmd[0, 1] > 0 and abs(omega_cmd[0, 0]) < 1e-6
    expected = gains.attitude_kp * gains.max_tilt
    assert omega_cmd[0, 1] == pytest.approx(min(expected, controller.params.omega_max_xy), rel=1e-4)


def test_integral_state_is_per_slot_and_reset_by_mask() -> None:
    controller = CascadeController(num_slots=3)
    rotation = np.eye(3, dtype=np.float32)[None].repeat(2, axis=0)
    error = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=np.float32)
    controller.velocity_action(rotation, np.zeros((2, 3), dtype=np.float32), error, index=np.array([0, 2]))
    state = controller._integral.copy()
    assert np.abs(state[1]).sum() == 0 and state[0, 0] > 0 and state[2, 2] > 0
    controller.reset(np.array([True, False, False]))
    assert np.abs(controller._integral[0]).sum() == 0 and controller._integral[2, 2] > 0


def test_bad_gains_are_rejected() -> None:
    with pytest.raises(ConfigError, match="max_tilt"):
        CascadeGains(max_tilt=2.0)
    with pytest.raises(ConfigError, match="velocity_kp"):
        CascadeGains(velocity_kp=(1.0, -1.0, 1.0))


def test_hold_action_takes_off_from_the_floor_and_holds_yaw() -> None:
    params = QuadrotorParams.crazyflie_brushless()
    sim = QuadrotorSim(2, params=params)
    sim.reset(np.ones(2, dtype=bool), QuadrotorState.at_rest(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])))
    controller = CascadeController(params)
    target = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.5]], dtype=np.float32)
    for _ in range(250):
        sim.step(controller.hold_action(sim.state, target, yaw_ref=np.zeros(2)))
    np.testing.assert_allclose(np.asarray(sim.state.pos), target, atol=0.02)
    np.testing.assert_allclose(np.asarray(sim.state.vel), 0.0, atol=0.05)


def test_reset_with_a_longer_mask_grows_the_state() -> None:
    controller = CascadeController(num_slots=2)
    controller.reset(np.array([True, False, True, False]))
    assert controller.num_slots == 4
    controller.reset()
    assert controller.num_slots is None


def test_vertical_demand_has_priority_over_tilt_when_thrust_saturates() -> None:
    params = QuadrotorParams.crazyflie_brushless()
    controller = CascadeController(params)
    rotation = np.eye(3, dtype=np.float32)[None]
    available = controller.gains.thrust_margin * params.thrust_max / params.mass
    vertical_limit = available * np.cos(controller.gains.reserved_tilt)
    climb = vertical_limit - GRAVITY - 0.5  # leaves only a little thrust for the horizontal demand
    actions = controller.acceleration_action(rotation, np.array([[20.0, 0.0, climb]], dtype=np.float32))
    omega_cmd, thrust = action_to_command(actions, params)
    spare = np.sqrt(available**2 - (climb + GRAVITY) ** 2)
    expected_tilt = np.arctan2(spare, climb + GRAVITY)
    assert omega_cmd[0, 1] == pytest.approx(controller.gains.attitude_kp * expected_tilt, rel=1e-3)
    assert thrust[0] == pytest.approx(params.mass * (climb + GRAVITY), rel=1e-3)  # vertical demand met


def test_vertical_demand_leaves_the_reserved_tilt_to_the_horizontal_demand() -> None:
    params = QuadrotorParams.crazyflie_brushless()
    controller = CascadeController(params)
    rotation = np.eye(3, dtype=np.float32)[None]
    reserved = controller.gains.reserved_tilt
    for climb in (20.0, 40.0):  # vertical demands beyond the whole thrust budget
        actions = controller.acceleration_action(rotation, np.array([[20.0, 0.0, climb]], dtype=np.float32))
        omega_cmd, _ = action_to_command(actions, params)
        assert omega_cmd[0, 1] == pytest.approx(controller.gains.attitude_kp * reserved, rel=1e-3)


def test_horizontal_share_moves_boundedly_with_the_vertical_demand() -> None:
    params = QuadrotorParams.crazyflie_brushless()
    controller = CascadeController(params)
    available = controller.gains.thrust_margin * params.thrust_max / params.mass
    climbs = np.linspace(0.0, available, 2001, dtype=np.float32) - GRAVITY
    accel = np.stack([np.full_like(climbs, 50.0), np.zeros_like(climbs), climbs], axis=1)
    force = controller._limited_force(accel)
    slope = np.abs(np.diff(force[:, 0]) / np.diff(climbs))
    bound = 1.0 / np.tan(controller.gains.reserved_tilt)
    assert slope.max() <= bound * 1.01, (slope.max(), bound)


def test_reserved_tilt_is_validated() -> None:
    with pytest.raises(ConfigError, match="reserved_tilt"):
        CascadeGains(reserved_tilt=0.0)
    with pytest.raises(ConfigError, match="reserved_tilt"):
        CascadeGains(reserved_tilt=1.0, max_tilt=0.5)
