"""The one implementation of the physics step (eq. 1) and the body-rate PID, on struct-of-arrays buffers.

Every quantity is a row of a (rows, N) buffer, so each operation touches all drones of a chunk in one
call and writes into a preallocated ``out=`` buffer (``ArrayOps``; numpy or torch). Three buffers:

- state rows (``S_*``): position, quaternion (w, x, y, z, then x, y again so cyclic cross products are
  plain slices), velocity, body rates (x, y, z, x, y), rotor speeds, half the thrust direction b3/2 of the
  current attitude, the PID integral, the previous body rates, the rate and thrust commands;
- parameter rows (``P_*``): per-drone coefficients with dt folded in, from ``parameter_rows``;
- scratch rows, one set per chunk.

Integration of one step of length dt under rotor speed commands Omega_cmd (held over the step): the
motor update is exact (Omega <- a Omega + (1 - a) Omega_cmd, a = exp(-dt / tau_mot), clamped); forces
and torques use the midpoint rotor speeds; body rates integrate the gyroscopic term with Heun's method;
the attitude rotates by the mean of the old and new body rates (then renormalized); velocity uses the
mean of the old and new thrust directions (trapezoid) and position the mean of the old and new
velocities. Every part is second order in dt except the small linear drag, taken at the old velocity
(relative error about dt (sum Omega) k / (2 m), 2e-4 in a climb). Against a tight ``solve_ivp``
solution of an aggressive manoeuvre the position error over 1 s at dt = 2 ms is about 2 mm
(tests/dynamics/test_accuracy.py).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from skyduel.dynamics.backend import ArrayOps
from skyduel.dynamics.params import GRAVITY, QuadrotorParams
from skyduel.dynamics.randomization import ParameterMultipliers

# ---- state buffer rows ----
S_POS = slice(0, 3)
S_QW = 3
S_QUAT = slice(3, 7)
S_QV_EXT = slice(4, 9)  # x, y, z, x, y
S_VEL = slice(9, 12)
S_OMEGA = slice(12, 15)
S_OMEGA_EXT = slice(12, 17)  # wx, wy, wz, wx, wy
S_ROTOR = slice(17, 21)
S_B3_HALF = slice(21, 24)  # R(q) e_z / 2 of the current attitude
S_INTEGRAL = slice(24, 27)  # sum of rate errors (integral / dt)
S_PREV_EXT = slice(27, 32)  # body rates of the previous step, extended like S_OMEGA_EXT
S_OMEGA_CMD = slice(32, 35)
S_ROTOR_SQ_CMD = 35  # collective thrust command as rotor speed squared per rotor: T / (4 k_eta)
S_WRENCH = slice(35, 39)  # [T / (4 k_eta), roll, yaw, pitch] in rotor-speed^2 units (PID output)
S_B3_SPARE = slice(39, 42)  # the next b3 / 2; swapped with S_B3_HALF after every step
STATE_ROWS = 42

# ---- parameter rows (per drone, dt folded in) ----
P_ALPHA = 0  # exp(-dt / tau_mot)
P_FORCE = slice(1, 5)  # [dt k_eta / (8 m), dt d k_eta / (4 J_x), dt k_m / (4 J_z), dt d k_eta / (4 J_y)]
P_GYRO = slice(5, 8)  # dt (J_z - J_y) / J_x, dt (J_x - J_z) / J_y, dt (J_y - J_x) / J_z
P_KP = slice(8, 11)  # K_p, K_i dt and K_d / dt, each times P_TORQUE_J (angular acceleration -> torque)
P_KI = slice(11, 14)
P_KD = slice(14, 17)
P_TORQUE_J = slice(17, 20)  # J / (4 d k_eta), J / (4 d k_eta), J / (4 k_m): alpha -> rotor-speed^2 split
P_TORQUE_GYRO = slice(20, 23)  # (J_z - J_y), (J_x - J_z), (J_y - J_x) scaled as P_TORQUE_J
P_INV_4KETA = 23  # 1 / (4 k_eta)
P_DRAG_XY = 24  # dt k_xy / (4 m)
P_DRAG_Z = 25  # dt (k_z - k_xy) / (4 m)
P_GYRO_HALF = slice(26, 29)  # P_GYRO / 2
PARAM_ROWS = 29

# ---- scratch rows: (name, first row, number of rows) ----
_SCRATCH = (("err", 3), ("alpha", 3), ("tmp3", 3), ("prod", 3), ("ab", 4), ("cmd", 4),
            ("rotor_new", 4), ("mid", 4), ("mid_sq", 4), ("pairs", 4), ("force", 4), ("sig2", 2), ("sig", 1),
            ("omega_sum", 5), ("cross", 3), ("dq", 4), ("quat_sq", 4), ("norm", 1),
            ("tmp2", 2), ("b3_mean", 3), ("dot", 1), ("scale_z", 1), ("scale_xy", 1), ("dv", 3))
SCRATCH_ROWS = sum(rows for _, rows in _SCRATCH)


def parameter_rows(params: QuadrotorParams, multipliers: ParameterMultipliers | None, dt: float,
                   num: int) -> np.ndarray:
    """Per-drone coefficient rows (PARAM_ROWS, num), float64, of ``params`` scaled by ``multipliers``."""
    if multipliers is None:
        multipliers = ParameterMultipliers.ones(num)
    if multipliers.num_drones != num:
        raise ValueError(f"multipliers have {multipliers.num_drones} drones, expected {num}")
    mass = params.mass * multipliers.mass
    inertia = np.asarray(params.inertia)[None, :] * multipliers.inertia  # (num, 3)
    jx, jy, jz = inertia.T
    k_eta = params.k_eta * multipliers.k_eta
    k_m = params.k_m * multipliers.k_m
    tau_mot = params.tau_mot * multipliers.tau_mot
    k_xy = params.k_aero_xy * multipliers.aero_drag
    k_z = params.k_aero_z * multipliers.aero_drag
    d = params.arm_length / math.sqrt(2.0)
    rows = np.empty((PARAM_ROWS, num), dtype=np.float64)
    rows[P_ALPHA] = np.exp(-dt / tau_mot)
    rows[P_FORCE] = dt * np.stack([k_eta / (8.0 * mass), d * k_eta / (4.0 * jx), k_m / (4.0 * jz),
                                   d * k_eta / (4.0 * jy)])
    rows[P_GYRO] = dt * np.stack([(jz - jy) / jx, (jx - jz) / jy, (jy - jx) / jz])
    rows[P_GYRO_HALF] = 0.5 * rows[P_GYRO]
    split = np.stack([1.0 / (4.0 * d * k_eta), 1.0 / (4.0 * d * k_eta), 1.0 / (4.0 * k_m)])
    rows[P_TORQUE_J] = split * inertia.T
    rows[P_KP] = rows[P_TORQUE_J] * (np.asarray(params.rate_kp)[None, :] * multipliers.rate_kp).T
    rows[P_KI] = rows[P_TORQUE_J] * dt * (np.asarray(params.rate_ki)[None, :] * multipliers.rate_ki).T
    rows[P_KD] = rows[P_TORQUE_J] * (np.asarray(params.rate_kd)[None, :] * multipliers.rate_kd).T / dt
    rows[P_TORQUE_GYRO] = split * np.stack([jz - jy, jx - jz, jy - jx])
    rows[P_INV_4KETA] = 1.0 / (4.0 * k_eta)
    rows[P_DRAG_XY] = dt * k_xy / (4.0 * mass)
    rows[P_DRAG_Z] = dt * (k_z - k_xy) / (4.0 * mass)
    return rows


class Views:
    """Named row views of one chunk of the state, parameter and scratch buffers, plus constants."""

    def __init__(self, ops: ArrayOps, state: Any, param: Any, scratch: Any, params: QuadrotorParams,
                 dt: float, integral_limit: Any) -> None:
        """Slice the buffers (all of shape (rows, width)) into named views."""
        self.ops = ops
        self.dt = dt
        self.half_g_dt = 0.5 * GRAVITY * dt
        self.quarter_dt = 0.25 * dt
        self.omega_max = float(params.omega_max)
        self.omega_max_sq = float(params.omega_max) ** 2
        self.integral_limit = integral_limit  # (3, 1) limit of the error sum
        self.neg_integral_limit = -integral_limit
        self.s = state
        self.pos, self.qw, self.quat, self.qv_ext = state[S_POS], state[S_QW], state[S_QUAT], state[S_QV_EXT]
        self.vel, self.omega, self.omega_ext = state[S_VEL], state[S_OMEGA], state[S_OMEGA_EXT]
        self.rotor, self.b3_half, self.integral = state[S_ROTOR], state[S_B3_HALF], state[S_INTEGRAL]
        self.prev_ext, self.omega_cmd = state[S_PREV_EXT], state[S_OMEGA_CMD]
        self.rotor_sq_cmd, self.tau = state[S_ROTOR_SQ_CMD], state[S_WRENCH]
        self.b3_spare = state[S_B3_SPARE]
        self.p = param
        self.alpha_mot, self.force_coef, self.gyro = param[P_ALPHA], param[P_FORCE], param[P_GYRO]
        self.gyro_half = param[P_GYRO_HALF]
        self.kp, self.ki, self.kd = param[P_KP], param[P_KI], param[P_KD]
        self.torque_j, self.torque_gyro = param[P_TORQUE_J], param[P_TORQUE_GYRO]
        self.drag_xy, self.drag_z = param[P_DRAG_XY], param[P_DRAG_Z]
        row = 0
        for name, rows in _SCRATCH:
            setattr(self, name, scratch[row] if rows == 1 else scratch[row:row + rows])
            row += rows


def thrust_direction_half(ops: ArrayOps, qw: Any, qv_ext: Any, out: Any, tmp2: Any) -> None:
    """Write b3 / 2 = R(q) e_z / 2 = [xz + wy, yz - wx, 1/2 - x^2 - y^2] of unit quaternions into ``out``."""
    ops.mul(qv_ext[0:2], qv_ext[2], out=out[0:2])  # [xz, yz]
    ops.mul(qv_ext[1:4:2], qw, out=tmp2)  # [wy, wx]
    ops.add(out[0], tmp2[0], out=out[0])
    ops.sub(out[1], tmp2[1], out=out[1])
    ops.mul(qv_ext[0:2], qv_ext[0:2], out=tmp2)
    ops.add(tmp2[0], tmp2[1], out=out[2])
    ops.rsub(0.5, out[2], out=out[2])


def gyro_products(v: Views) -> None:
    """Write [wy wz, wz wx, wx wy] of the current body rates into ``v.prod``."""
    v.ops.mul(v.omega_ext[1:4], v.omega_ext[2:5], out=v.prod)


def rate_pid(v: Views) -> None:
    """Body-rate PID -> wrench -> allocation -> rotor speed commands in ``v.cmd`` (needs gyro_products).

    Desired angular acceleration alpha = K_p e + K_i int(e) - K_d d(omega)/dt (derivative on the
    measurement, so rate-command steps cause no kick), e = omega_cmd - omega, the integral clamped to
    +-rate_integral_limit (anti-windup). Torque tau = J alpha + omega x J omega; with the collective thrust
    T the wrench is inverted exactly through [1 1 1 1; M] (its rows are orthogonal), rotor thrusts are
    clamped to [0, k_eta Omega_max^2] and turned into speeds Omega_cmd = sqrt(f / k_eta).
    """
    ops = v.ops
    add, sub, mul = ops.add, ops.sub, ops.mul
    err, alpha, tmp3, tau, ab, cmd = v.err, v.alpha, v.tmp3, v.tau, v.ab, v.cmd
    sub(v.omega_cmd, v.omega, out=err)
    add(v.integral, err, out=v.integral)
    ops.clip(v.integral, v.neg_integral_limit, v.integral_limit, out=v.integral)
    # J alpha (the gains carry J), then the torque in rotor-speed^2 units: tau rows are
    # [T / (4 k_eta), roll, yaw, pitch] and tau[0] is the held thrust command.
    mul(v.kp, err, out=alpha)
    mul(v.ki, v.integral, out=tmp3)
    add(alpha, tmp3, out=alpha)
    sub(v.omega, v.prev_ext[0:3], out=tmp3)
    mul(v.kd, tmp3, out=tmp3)
    sub(alpha, tmp3, out=alpha)
    mul(v.torque_gyro, v.prod, out=tmp3)
    add(alpha[0:2], tmp3[0:2], out=tau[1::2])
    add(alpha[2], tmp3[2], out=tau[2])
    # f_1..4 / k_eta = u -+ roll -+ pitch +- yaw (X configuration, firmware motor order).
    add(tau[0:2], tau[2:4], out=ab[0:2])
    sub(tau[0:2], tau[2:4], out=ab[2:4])
    sub(ab[0::2], ab[1::2], out=cmd[0:2])
    add(ab[0::2], ab[1::2], out=cmd[2:4])
    ops.clip(cmd, 0.0, v.omega_max_sq, out=cmd)
    ops.sqrt(cmd, out=cmd)


def physics(v: Views) -> None:
    """One step of eq. (1) under the rotor speed commands in ``v.cmd`` (needs gyro_products)."""
    ops = v.ops
    add, sub, mul = ops.add, ops.sub, ops.mul
    ops.copy(v.prev_ext, v.omega_ext)
    # Motor: exact first-order update, clamped; forces from the midpoint speeds (mid = 2 Omega_mid).
    rotor_new, mid, mid_sq, pairs, force = v.rotor_new, v.mid, v.mid_sq, v.pairs, v.force
    sub(v.rotor, v.cmd, out=rotor_new)
    mul(rotor_new, v.alpha_mot, out=rotor_new)
    add(rotor_new, v.cmd, out=rotor_new)
    add(v.rotor, rotor_new, out=mid)
    ops.clip(rotor_new, 0.0, v.omega_max, out=v.rotor)
    mul(mid, mid, out=mid_sq)
    add(mid_sq[0:2], mid_sq[2:4], out=pairs[0:2])  # [a1 + a3, a2 + a4]
    sub(mid_sq[2:4], mid_sq[0:2], out=pairs[2:4])  # [a3 - a1, a4 - a2]
    add(pairs[0::2], pairs[1::2], out=force[0:2])  # [sum, roll]
    sub(pairs[0::2], pairs[1::2], out=force[2:4])  # [yaw, pitch]
    mul(force, v.force_coef, out=force)  # [dv_thrust / 2, d omega_x, d omega_z, d omega_y]
    add(mid[0:2], mid[2:4], out=v.sig2)
    add(v.sig2[0], v.sig2[1], out=v.sig)  # 2 sum(Omega_mid)
    # Body rates: midpoint propulsive torque; gyroscopic term by Heun's method (explicit predictor, then
    # the mean of the term at the old and the predicted rates).
    tmp3, omega, omega_ext = v.tmp3, v.omega, v.omega_ext
    mul(v.gyro, v.prod, out=tmp3)
    sub(omega, tmp3, out=omega)
    add(omega[0:2], force[1::2], out=omega[0:2])
    add(omega[2], force[2], out=omega[2])
    ops.copy(omega_ext[3:5], omega[0:2])
    mul(omega_ext[1:4], omega_ext[2:5], out=tmp3)
    sub(v.prod, tmp3, out=tmp3)
    mul(v.gyro_half, tmp3, out=tmp3)
    add(omega, tmp3, out=omega)
    ops.copy(omega_ext[3:5], omega[0:2])
    # Attitude: q <- normalize(q + dt/2 q (x) [0, (omega_old + omega_new) / 2]).
    ws, cross, dq, qv_ext, qw = v.omega_sum, v.cross, v.dq, v.qv_ext, v.qw
    add(v.prev_ext, v.omega_ext, out=ws)
    mul(qv_ext[1:4], ws[2:5], out=cross)
    mul(qv_ext[2:5], ws[1:4], out=tmp3)
    sub(cross, tmp3, out=cross)
    mul(ws[0:3], qw, out=dq[1:4])
    add(dq[1:4], cross, out=dq[1:4])
    mul(qv_ext[0:3], ws[0:3], out=tmp3)
    add(tmp3[0], tmp3[1], out=dq[0])
    add(dq[0], tmp3[2], out=dq[0])
    mul(dq[0], -v.quarter_dt, out=dq[0])
    mul(dq[1:4], v.quarter_dt, out=dq[1:4])
    quat, quat_sq, norm = v.quat, v.quat_sq, v.norm
    add(quat, dq, out=quat)
    mul(quat, quat, out=quat_sq)
    add(quat_sq[0:2], quat_sq[2:4], out=quat_sq[0:2])
    add(quat_sq[0], quat_sq[1], out=norm)
    ops.sqrt(norm, out=norm)
    ops.div(quat, norm, out=quat)
    ops.copy(qv_ext[3:5], quat[1:3])
    # Translation: thrust along the mean of the old and new b3, drag -(sum Omega) K_aero v_B, gravity.
    b3_new, b3_mean, dot, dv = v.b3_spare, v.b3_mean, v.dot, v.dv
    thrust_direction_half(ops, qw, qv_ext, b3_new, v.tmp2)
    add(v.b3_half, b3_new, out=b3_mean)
    v.b3_half, v.b3_spare = b3_new, v.b3_half
    vel = v.vel
    mul(b3_mean, vel, out=tmp3)
    add(tmp3[0], tmp3[1], out=dot)
    add(dot, tmp3[2], out=dot)
    mul(v.sig, v.drag_z, out=v.scale_z)
    mul(v.scale_z, dot, out=v.scale_z)
    sub(force[0], v.scale_z, out=v.scale_z)
    mul(b3_mean, v.scale_z, out=dv)
    mul(v.sig, v.drag_xy, out=v.scale_xy)
    mul(vel, v.scale_xy, out=tmp3)
    sub(dv, tmp3, out=dv)
    sub(dv[2], v.half_g_dt, out=dv[2])  # dv is half the velocity change
    add(vel, dv, out=vel)
    mul(vel, v.dt, out=tmp3)
    add(v.pos, tmp3, out=v.pos)
    add(vel, dv, out=vel)


def prepare_rows(v: Views) -> None:
    """Fill the derived state rows (extended copies, b3 / 2) after the state rows were written."""
    ops = v.ops
    ops.copy(v.qv_ext[3:5], v.quat[1:3])
    ops.copy(v.omega_ext[3:5], v.omega[0:2])
    thrust_direction_half(ops, v.qw, v.qv_ext, v.b3_half, v.tmp2)
