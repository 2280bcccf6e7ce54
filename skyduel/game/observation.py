"""The observation of eq. (obs): ``[R_flat, v_B, omega, p_W, R^T dp, R^T dv]`` in R^24.

For observing drone i and opponent j: ``R_flat`` is ``R(q_i)`` (body -> world) flattened row-major,
``v_B = R^T v_i``, ``omega`` the body rates of i, ``p_W`` the world position of i,
``dp = p_j - p_i`` and ``dv = v_j - v_i`` (world frame) rotated into i's body frame by ``R(q_i)^T``.
Everything is plain elementwise array arithmetic, so one implementation serves numpy and torch.
"""

from __future__ import annotations

from typing import Any

from skyduel.dynamics.state import QuadrotorState
from skyduel.game import _arrays

__all__ = ["OBS_DIM", "OBS_SLICES", "observe", "observe_arrays", "rotation_matrix_flat", "rotation_rows"]

OBS_DIM = 24
"""Length of one observation vector."""

OBS_SLICES: dict[str, slice] = {
    "rotation": slice(0, 9),
    "velocity_body": slice(9, 12),
    "omega": slice(12, 15),
    "position": slice(15, 18),
    "relative_position_body": slice(18, 21),
    "relative_velocity_body": slice(21, 24),
}
"""Where each term of eq. (obs) sits in the observation vector."""


def rotation_rows(quat: Any) -> Any:
    """Return ``R(q)`` (body -> world) of quaternions ``(M, 4)`` (w, x, y, z) as ``(9, M)``: row k is entry k.

    Component-major so that each entry is one contiguous array (fast elementwise arithmetic). Uses the
    homogeneous form (diagonal ``w^2 + x^2 - y^2 - z^2`` etc.), exact for unit quaternions.
    """
    rows = _arrays.empty(quat, (9, quat.shape[0]))
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    rows[0] = ww + xx - yy - zz
    rows[1] = 2.0 * (xy - wz)
    rows[2] = 2.0 * (xz + wy)
    rows[3] = 2.0 * (xy + wz)
    rows[4] = ww - xx + yy - zz
    rows[5] = 2.0 * (yz - wx)
    rows[6] = 2.0 * (xz - wy)
    rows[7] = 2.0 * (yz + wx)
    rows[8] = ww - xx - yy + zz
    return rows


def rotation_matrix_flat(quat: Any) -> Any:
    """Return ``R(q)`` (body -> world) of quaternions ``(M, 4)`` (w, x, y, z), row-major ``(M, 9)``."""
    return rotation_rows(quat).T


def _rotate_to_body(rows: Any, vector: Any, out: Any) -> None:
    """Write ``R^T vector`` ``(M, 3)`` into ``out`` ``(M, 3)``; ``R`` as ``rotation_rows`` gives it."""
    x0, x1, x2 = vector[:, 0], vector[:, 1], vector[:, 2]
    for j in range(3):  # (R^T x)_j = sum_i R_ij x_i: three columns, not a loop over drones
        out[:, j] = rows[j] * x0 + rows[3 + j] * x1 + rows[6 + j] * x2


def observe_arrays(pos: Any, quat: Any, vel: Any, omega: Any, relative_position: Any,
                   relative_velocity: Any) -> Any:
    """Observations ``(M, 24)`` of drones ``(pos, quat, vel, omega)`` given world-frame ``dp``, ``dv``."""
    obs = _arrays.empty(pos, (pos.shape[0], OBS_DIM))
    rows = rotation_rows(quat)
    obs[:, 0:9] = rows.T
    _rotate_to_body(rows, vel, obs[:, 9:12])
    obs[:, 12:15] = omega
    obs[:, 15:18] = pos
    _rotate_to_body(rows, relative_position, obs[:, 18:21])
    _rotate_to_body(rows, relative_velocity, obs[:, 21:24])
    return obs


def observe(own: QuadrotorState, opponent: QuadrotorState) -> Any:
    """Return the eq. (obs) observations ``(N, 24)`` of drones ``own`` facing drones ``opponent``."""
    if own.num_drones != opponent.num_drones:
        raise ValueError(f"observe: own has {own.num_drones} drones but opponent has {opponent.num_drones}")
    return observe_arrays(own.pos, own.quat, own.vel, own.omega, opponent.pos - own.pos,
                          opponent.vel - own.vel)
