"""The paper's action mapping: a in [-1, 1]^4 -> body-rate command (rad/s) and collective thrust (N).

omega_cmd_xy = a_12 * omega_max^xy, omega_cmd_z = a_3 * omega_max^z, T_cmd = (a_4 + 1) / 2 * T_max.
``command_to_action`` is its inverse (clamped), for controllers that think in rates and thrust.
"""

from __future__ import annotations

from typing import Any

from skyduel.dynamics.backend import is_torch
from skyduel.dynamics.params import QuadrotorParams

__all__ = ["action_to_command", "command_to_action"]


def _check_shape(name: str, array: Any, width: int | None) -> None:
    """Raise a ValueError naming the shape when ``array`` is not (N, width) (or (N,) for width None)."""
    shape = tuple(array.shape)
    if width is None:
        if len(shape) != 1:
            raise ValueError(f"{name} must have shape (N,), got {shape}")
    elif len(shape) != 2 or shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {shape}")


def _as_array(value: Any) -> Any:
    """Return torch tensors as they are and anything else as a floating numpy array."""
    if is_torch(value):
        return value if value.is_floating_point() else value.float()
    import numpy as np

    array = np.asarray(value)
    return array if np.issubdtype(array.dtype, np.floating) else array.astype(np.float32)


def action_to_command(actions: Any, params: QuadrotorParams) -> tuple[Any, Any]:
    """Map actions (N, 4), clamped to [-1, 1], to (omega_cmd (N, 3) [rad/s], thrust_cmd (N,) [N])."""
    actions = _as_array(actions)
    _check_shape("actions", actions, 4)
    clamped = actions.clip(-1.0, 1.0)
    omega_cmd = clamped[:, :3] * 1.0  # a copy in either backend
    omega_cmd[:, :2] *= params.omega_max_xy
    omega_cmd[:, 2] *= params.omega_max_z
    thrust_cmd = (clamped[:, 3] + 1.0) * (0.5 * params.thrust_max)
    return omega_cmd, thrust_cmd


def command_to_action(omega_cmd: Any, thrust_cmd: Any, params: QuadrotorParams) -> Any:
    """Inverse of ``action_to_command``: (omega_cmd (N, 3), thrust_cmd (N,)) -> actions (N, 4) in [-1, 1]."""
    omega_cmd = _as_array(omega_cmd)
    thrust_cmd = _as_array(thrust_cmd)
    _check_shape("omega_cmd", omega_cmd, 3)
    _check_shape("thrust_cmd", thrust_cmd, None)
    if thrust_cmd.shape[0] != omega_cmd.shape[0]:
        raise ValueError(f"omega_cmd {tuple(omega_cmd.shape)} and thrust_cmd {tuple(thrust_cmd.shape)} "
                         "disagree on N")
    if is_torch(omega_cmd):
        import torch

        actions = torch.empty((omega_cmd.shape[0], 4), dtype=omega_cmd.dtype, device=omega_cmd.device)
    else:
        import numpy as np

        actions = np.empty((omega_cmd.shape[0], 4), dtype=omega_cmd.dtype)
    actions[:, :2] = omega_cmd[:, :2] / params.omega_max_xy
    actions[:, 2] = omega_cmd[:, 2] / params.omega_max_z
    actions[:, 3] = thrust_cmd * (2.0 / params.thrust_max) - 1.0
    return actions.clip(-1.0, 1.0)
