"""Analytic checks of ``step`` (eq. 1): hover, free fall, climb, yaw spin-up, motor lag, unit quaternion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skyduel.dynamics import GRAVITY, QuadrotorParams, QuadrotorSim, QuadrotorState, step


def _state(num: int, rotor: float | np.ndarray, dtype=np.float64, z: float = 1.0) -> QuadrotorState:
    """Level drones at rest at height ``z`` with the given rotor speeds."""
    state = QuadrotorState.at_rest(np.tile([0.0, 0.0, z], (num, 1)), 0.0, dtype=dtype)
    state.rotor[:] = rotor
    return state


def test_hover_rotor_speed_holds_position_within_a_millimetre_for_ten_seconds(
        params: QuadrotorParams) -> None:
    hover = params.hover_rotor_speed
    state = _state(2, hover, dtype=np.float32)
    command = np.full((2, 4), hover, dtype=np.float32)
    for _ in range(5000):
        state = step(state, params, command, 0.002)
    assert np.abs(state.pos - [0.0, 0.0, 1.0]).max() < 1e-3
    np.testing.assert_allclose(state.quat, [[1.0, 0.0, 0.0, 0.0]] * 2, atol=1e-6)


def test_closed_loop_hover_through_the_rate_pid_stays_within_a_millimetre(params: QuadrotorParams) -> None:
    sim = QuadrotorSim(3, params)
    sim.reset(None, QuadrotorState.at_rest(np.tile([0.0, 0.0, 1.0], (3, 1)), params.hover_rotor_speed))
    actions = np.zeros((3, 4), dtype=np.float32)
    actions[:, 3] = 2.0 * params.mass * GRAVITY / params.thrust_max - 1.0
    for _ in range(500):  # 10 s at 50 Hz
        sim.step(actions)
    assert np.abs(sim.state.pos - [0.0, 0.0, 1.0]).max() < 1e-3


def test_free_fall_from_rest_follows_g_t_squared_over_two(params: QuadrotorParams) -> None:
    state = _state(1, 0.0, z=10.0)
    zero = np.zeros((1, 4))
    dt = 0.002
    for k in range(1, 501):
        state = step(state, params, zero, dt)
        if k % 100 == 0:
            t = k * dt
            assert state.pos[0, 2] == pytest.approx(10.0 - GRAVITY * t**2 / 2, abs=1e-9)
            assert state.vel[0, 2] == pytest.approx(-GRAVITY * t, abs=1e-9)
    np.testing.assert_allclose(state.pos[0, :2], 0.0, atol=1e-12)


@pytest.mark.parametrize("drag", [False, True])
def test_collective_thrust_climb_matches_the_analytic_motion(params: QuadrotorParams, drag: bool) -> None:
    if not drag:
        params = params.replace(k_aero_xy=0.0, k_aero_z=0.0)
    rotor = 1.3 * params.hover_rotor_speed
    state = _state(1, rotor)
    command = np.full((1, 4), rotor)
    dt, steps = 0.002, 500
    for _ in range(steps):
        state = step(state, params, command, dt)
    t = steps * dt
    accel = 4 * params.k_eta * rotor**2 / params.mass - GRAVITY  # at zero speed
    damping = 4 * rotor * params.k_aero_z / params.mass  # (sum Omega) k_z / m
    if drag:
        speed = accel / damping * (1 - math.exp(-damping * t))
        height = accel / damping * (t - (1 - math.exp(-damping * t)) / damping)
    else:
        speed, height = accel * t, accel * t**2 / 2
    # The linear drag term is integrated explicitly: relative error about dt * damping / 2 (2e-4 here).
    tolerance = dt * damping if drag else 1e-9
    assert accel > 5.0
    assert state.vel[0, 2] == pytest.approx(speed, rel=tolerance)
    assert state.pos[0, 2] - 1.0 == pytest.approx(height, rel=tolerance)
    np.testing.assert_allclose(state.omega, 0.0, atol=1e-9)


def test_pure_yaw_torque_spins_up_at_tau_over_jzz(params: QuadrotorParams) -> None:
    hover = params.hover_rotor_speed
    rotor = np.array([[1.1 * hover, 0.9 * hover, 1.1 * hover, 0.9 * hover]])  # M1, M3 vs M2, M4
    state = _state(1, rotor)
    torque = params.k_m * (2 * rotor[0, 0] ** 2 - 2 * rotor[0, 1] ** 2)
    torques = params.allocation @ (params.k_eta * rotor[0] ** 2)
    np.testing.assert_allclose(torques, [0.0, 0.0, torque], atol=1e-15)
    dt, steps = 0.002, 250
    for _ in range(steps):
        state = step(state, params, rotor, dt)
    t = steps * dt
    assert state.omega[0, 2] == pytest.approx(torque / params.inertia[2] * t, rel=1e-9)
    np.testing.assert_allclose(state.omega[0, :2], 0.0, atol=1e-12)
    yaw = 2 * math.atan2(state.quat[0, 3], state.quat[0, 0])
    assert yaw == pytest.approx(torque / params.inertia[2] * t**2 / 2, rel=1e-4)


def test_motor_update_is_the_exact_exponential(params: QuadrotorParams) -> None:
    start = np.array([[100.0, 900.0, 1500.0, 2200.0]])
    command = np.array([[2000.0, 0.0, 1500.0, 300.0]])
    state = _state(1, start)
    dt = 0.002
    alpha = math.exp(-dt / params.tau_mot)
    for k in range(1, 51):
        state = step(state, params, command, dt)
        np.testing.assert_allclose(state.rotor, command + (start - command) * alpha**k, rtol=1e-12, atol=1e-9)


def test_rotor_speeds_and_commands_are_clamped_to_the_admissible_range(params: QuadrotorParams) -> None:
    state = _state(1, np.array([[-50.0, 0.0, 1000.0, 5000.0]]))
    command = np.array([[-1e4, 3e4, 1000.0, 2000.0]])
    stepped = step(state, params, command, 0.002)
    alpha = math.exp(-0.002 / params.tau_mot)
    clamped_start = np.array([0.0, 0.0, 1000.0, params.omega_max])
    clamped_command = np.array([0.0, params.omega_max, 1000.0, 2000.0])
    np.testing.assert_allclose(stepped.rotor[0], alpha * clamped_start + (1 - alpha) * clamped_command)


def _max_quaternion_norm_error(params: QuadrotorParams, physics_steps: int) -> float:
    """Fly 32 drones under random actions for ``physics_steps`` steps; return the worst |  |q| - 1 |."""
    rng = np.random.default_rng(0)
    num = 32
    sim = QuadrotorSim(num, params, policy_hz=5)  # 100 physics steps per call
    sim.reset(None, QuadrotorState.at_rest(rng.uniform(-1, 1, (num, 3)), params.hover_rotor_speed))
    worst = 0.0
    for _ in range(physics_steps // sim.substeps):
        sim.step(rng.uniform(-1.0, 1.0, (num, 4)))
        worst = max(worst, float(np.abs(np.linalg.norm(sim.state.quat, axis=1) - 1.0).max()))
    assert np.abs(sim.state.omega).max() > 1.0  # the drones did rotate
    return worst


def test_quaternion_stays_unit_over_1e4_steps(params: QuadrotorParams) -> None:
    assert _max_quaternion_norm_error(params, 10_000) < 1e-6


@pytest.mark.slow
def test_quaternion_stays_unit_over_1e5_steps(params: QuadrotorParams) -> None:
    assert _max_quaternion_norm_error(params, 100_000) < 1e-6
