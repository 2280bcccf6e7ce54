"""``step`` against an independent high-accuracy solution of eq. (1) (scipy ``solve_ivp``)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from skyduel.dynamics import GRAVITY, QuadrotorParams, QuadrotorState, step


def _rotation(q: np.ndarray) -> np.ndarray:
    """Body-to-world rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _eq1(params: QuadrotorParams, rotor_cmd: np.ndarray):
    """Right-hand side of eq. (1), written out independently of skyduel's kernel."""
    inertia = np.array(params.inertia)
    allocation = params.allocation
    k_aero = np.diag([params.k_aero_xy, params.k_aero_xy, params.k_aero_z])

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        q, v, omega, rotor = x[3:7], x[7:10], x[10:13], x[13:17]
        rot = _rotation(q)
        thrusts = params.k_eta * rotor**2
        f_prop = np.array([0.0, 0.0, thrusts.sum()])
        f_aero = -rotor.sum() * k_aero @ (rot.T @ v)
        acc = rot @ (f_prop + f_aero) / params.mass + np.array([0.0, 0.0, -GRAVITY])
        w, qx, qy, qz = q
        ox, oy, oz = omega
        q_dot = 0.5 * np.array([-qx * ox - qy * oy - qz * oz, w * ox + qy * oz - qz * oy,
                                w * oy - qx * oz + qz * ox, w * oz + qx * oy - qy * ox])
        omega_dot = (allocation @ thrusts - np.cross(omega, inertia * omega)) / inertia
        rotor_dot = (rotor_cmd - rotor) / params.tau_mot
        return np.concatenate([v, q_dot, acc, omega_dot, rotor_dot])

    return rhs


def _aggressive_commands(params: QuadrotorParams, steps: int, dt: float) -> np.ndarray:
    """Differential rotor speed commands, inside [0, omega_max], changing every step (held over it)."""
    t = np.arange(steps) * dt
    hover = params.hover_rotor_speed
    phases = np.array([0.0, 1.3, 2.1, 4.0])
    return hover * (1.1 + 0.3 * np.sin(2 * np.pi * 3.0 * t[:, None] + phases) * np.array([1, -1, 1, -1]))


def test_step_matches_solve_ivp_for_an_aggressive_manoeuvre() -> None:
    params = QuadrotorParams.crazyflie_brushless()
    dt, steps = 0.002, 500
    tilt = 0.5  # rad about an oblique axis
    axis = np.array([1.0, 0.5, 0.0]) / np.linalg.norm([1.0, 0.5, 0.0])
    quat = np.concatenate([[np.cos(tilt / 2)], np.sin(tilt / 2) * axis])
    x = np.concatenate([[0.0, 0.0, 1.0], quat, [1.0, -0.5, 0.3], [4.0, -3.0, 2.0],
                        np.full(4, 0.9 * params.hover_rotor_speed)])
    commands = _aggressive_commands(params, steps, dt)
    state = QuadrotorState(pos=x[None, 0:3], quat=x[None, 3:7], vel=x[None, 7:10], omega=x[None, 10:13],
                           rotor=x[None, 13:17])
    state32 = QuadrotorState(**{name: getattr(state, name).astype(np.float32) for name in state.FIELDS})
    max_error = 0.0
    max_error32 = 0.0
    for k in range(steps):
        solution = solve_ivp(_eq1(params, commands[k]), (0.0, dt), x, method="DOP853", rtol=1e-11, atol=1e-12)
        x = solution.y[:, -1]
        state = step(state, params, commands[k][None], dt)
        state32 = step(state32, params, commands[k][None].astype(np.float32), dt)
        max_error = max(max_error, float(np.linalg.norm(state.pos[0] - x[0:3])))
        max_error32 = max(max_error32, float(np.linalg.norm(state32.pos[0] - x[0:3])))
    print(f"max position error over 1 s: float64 {max_error:.2e} m, float32 {max_error32:.2e} m")
    # The manoeuvre is aggressive: it has moved and rotated a lot.
    assert np.linalg.norm(x[0:3] - [0.0, 0.0, 1.0]) > 0.5
    assert max_error < 0.01
    assert max_error32 < 0.01
    np.testing.assert_allclose(state.quat[0], x[3:7] / np.linalg.norm(x[3:7]), atol=1e-3)
    np.testing.assert_allclose(state.omega[0], x[10:13], atol=0.05)
    np.testing.assert_allclose(state.rotor[0], x[13:17], rtol=1e-6)
