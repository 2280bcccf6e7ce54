"""The body-rate PID, allocation and action mapping: step response, anti-windup, wrench inversion."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from skyduel.dynamics import (
    GRAVITY,
    ParameterMultipliers,
    QuadrotorParams,
    QuadrotorSim,
    QuadrotorState,
    action_to_command,
    command_to_action,
    kernel,
)


def _hover_action(params: QuadrotorParams) -> float:
    """The thrust action that carries the nominal weight."""
    return 2.0 * params.mass * GRAVITY / params.thrust_max - 1.0


def _step_response(params: QuadrotorParams, axis: int, action: float,
                   multipliers: ParameterMultipliers | None = None) -> tuple[np.ndarray, float]:
    """Body rate on ``axis`` every 2 ms for 1 s after a step of the rate action; returns (rates, target)."""
    sim = QuadrotorSim(1, params, policy_hz=500)  # one physics step per call, to record every sample
    sim.reset(None, QuadrotorState.at_rest(np.zeros((1, 3)), params.hover_rotor_speed), multipliers)
    actions = np.zeros((1, 4), dtype=np.float32)
    actions[0, 3] = _hover_action(params)
    actions[0, axis] = action
    rates = np.empty(500)
    for k in range(500):
        sim.step(actions)
        rates[k] = sim.state.omega[0, axis]
    target = action * (params.omega_max_xy if axis < 2 else params.omega_max_z)
    return rates, target


def _overshoot_and_settling(rates: np.ndarray, target: float, dt: float = 0.002) -> tuple[float, float]:
    """Overshoot fraction and the time after which the rate stays within 5% of the target."""
    overshoot = max(0.0, float((rates / target).max() - 1.0))
    outside = np.nonzero(np.abs(rates - target) > 0.05 * abs(target))[0]
    settling = (outside[-1] + 1) * dt if outside.size else 0.0
    return overshoot, settling


@pytest.mark.parametrize(("axis", "action"), [(0, 0.5), (1, -0.8), (2, 1.0), (2, -0.5)])
def test_rate_step_overshoots_under_20_percent_and_settles_within_a_quarter_second(
        params: QuadrotorParams, axis: int, action: float) -> None:
    rates, target = _step_response(params, axis, action)
    overshoot, settling = _overshoot_and_settling(rates, target)
    assert overshoot < 0.20
    assert settling < 0.25
    assert abs(rates[-1] - target) < 0.02 * abs(target)


def test_rate_step_stays_stable_at_the_table_one_extremes(params: QuadrotorParams) -> None:
    for tau, kp, kd, inertia in itertools.product([0.8, 1.2], [0.85, 1.15], [0.7, 1.2], [0.8, 1.2]):
        ones = ParameterMultipliers.ones(1)
        multipliers = ParameterMultipliers(
            mass=ones.mass, inertia=ones.inertia * inertia, k_eta=ones.k_eta, k_m=ones.k_m,
            tau_mot=ones.tau_mot * tau, aero_drag=ones.aero_drag, rate_kp=ones.rate_kp * kp,
            rate_ki=ones.rate_ki, rate_kd=ones.rate_kd * kd)
        rates, target = _step_response(params, 0, 0.5, multipliers)
        overshoot, settling = _overshoot_and_settling(rates, target)
        assert overshoot < 0.20
        assert settling < 0.3


def test_integral_is_clamped_when_the_rate_error_persists(params: QuadrotorParams) -> None:
    sim = QuadrotorSim(1, params)
    ones = ParameterMultipliers.ones(1)
    weak = ParameterMultipliers(**{**{name: getattr(ones, name) for name in ("mass", "inertia", "k_m",
                                                                              "tau_mot", "aero_drag",
                                                                              "rate_kp", "rate_ki",
                                                                              "rate_kd")},
                                   "k_eta": ones.k_eta * 1e-6})  # rotors with no authority
    sim.reset(None, QuadrotorState.at_rest(np.zeros((1, 3)), params.hover_rotor_speed), weak)
    for _ in range(50):
        sim.step(np.array([[1.0, -1.0, 0.0, 0.0]]))
    integral = sim._engine.state_rows[kernel.S_INTEGRAL, 0] * sim.physics_dt
    assert integral[0] == pytest.approx(params.rate_integral_limit[0], rel=1e-5)
    assert integral[1] == pytest.approx(-params.rate_integral_limit[1], rel=1e-5)
    assert abs(sim.state.omega[0, 0]) < 0.1


def test_allocation_inverts_the_wrench_exactly_inside_the_limits(params: QuadrotorParams) -> None:
    rng = np.random.default_rng(3)
    num = 16
    sim = QuadrotorSim(num, params, dtype="float64")
    omega = rng.uniform(-3, 3, (num, 3))
    state = QuadrotorState.at_rest(np.zeros((num, 3)), params.hover_rotor_speed, dtype=np.float64)
    state.omega[:] = omega
    sim.reset(None, state)
    omega_cmd = omega + rng.uniform(-0.05, 0.05, (num, 3))
    thrust = np.full(num, params.mass * GRAVITY)
    engine = sim._engine
    engine.set_commands(omega_cmd, thrust)
    views = engine._views[0]
    kernel.gyro_products(views)
    kernel.rate_pid(views)
    rotor_cmd = views.cmd.T  # (N, 4)
    thrusts = params.k_eta * rotor_cmd**2
    np.testing.assert_allclose(thrusts.sum(1), thrust, rtol=1e-12)
    inertia = np.array(params.inertia)
    error = omega_cmd - omega
    alpha = np.array(params.rate_kp) * error + np.array(params.rate_ki) * sim.physics_dt * error
    torque = inertia * alpha + np.cross(omega, inertia * omega)
    np.testing.assert_allclose(thrusts @ params.allocation.T, torque, rtol=1e-9, atol=1e-15)


def test_action_mapping_follows_the_paper_and_clamps(params: QuadrotorParams) -> None:
    actions = np.array([[0.5, -1.0, 0.25, 0.0], [3.0, -7.0, -2.0, 1.5], [0.0, 0.0, 0.0, -1.0]])
    omega_cmd, thrust_cmd = action_to_command(actions, params)
    np.testing.assert_allclose(omega_cmd[0], [0.5 * params.omega_max_xy, -params.omega_max_xy,
                                              0.25 * params.omega_max_z])
    np.testing.assert_allclose(omega_cmd[1], [params.omega_max_xy, -params.omega_max_xy, -params.omega_max_z])
    np.testing.assert_allclose(thrust_cmd, [0.5 * params.thrust_max, params.thrust_max, 0.0])
    np.testing.assert_allclose(command_to_action(omega_cmd, thrust_cmd, params), actions.clip(-1, 1))
    with pytest.raises(ValueError, match=r"\(N, 4\).*\(3, 3\)"):
        action_to_command(actions[:, :3], params)


@pytest.mark.parametrize(("axis", "sign", "moves"),
                         [(0, 1.0, (1, -1.0)), (1, 1.0, (0, 1.0)), (0, -1.0, (1, 1.0))])
def test_rate_actions_tilt_the_thrust_the_right_way(params: QuadrotorParams, axis: int, sign: float,
                                                    moves: tuple[int, float]) -> None:
    # A positive roll rate lifts the +y side (thrust tilts to -y); a positive pitch rate tilts it to +x.
    sim = QuadrotorSim(1, params)
    sim.reset(None, QuadrotorState.at_rest(np.zeros((1, 3)), params.hover_rotor_speed))
    actions = np.zeros((1, 4), dtype=np.float32)
    actions[0, 3] = _hover_action(params)
    actions[0, axis] = 0.3 * sign
    sim.step(actions)
    actions[0, axis] = 0.0
    for _ in range(10):
        sim.step(actions)
    coordinate, direction = moves
    assert direction * sim.state.vel[0, coordinate] > 0.05
    assert abs(sim.state.vel[0, 1 - coordinate]) < 0.05 * abs(sim.state.vel[0, coordinate])
