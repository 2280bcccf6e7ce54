"""``Engine``: the buffers of N drones (state, per-drone parameters, scratch) and the chunked step loops."""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.dynamics import kernel
from skyduel.dynamics.backend import ArrayOps
from skyduel.dynamics.params import QuadrotorParams
from skyduel.dynamics.randomization import ParameterMultipliers
from skyduel.dynamics.state import QuadrotorState

__all__ = ["DEFAULT_CHUNK", "Engine"]

DEFAULT_CHUNK = 4096  # drones per chunk on the CPU: keeps one chunk's rows in the L2 cache


class Engine:
    """State, parameter and scratch buffers of N drones and the loops that step them chunk by chunk."""

    def __init__(self, num_drones: int, params: QuadrotorParams, dt: float, ops: ArrayOps,
                 chunk: int | None = None) -> None:
        """Allocate buffers for ``num_drones`` drones (nominal parameters, all at rest at the origin)."""
        if num_drones < 1:
            raise ValueError(f"num_drones must be >= 1, got {num_drones}")
        self.num_drones = num_drones
        self.params = params
        self.dt = dt
        self.ops = ops
        on_gpu = getattr(ops, "device", None) is not None and str(ops.device) != "cpu"
        self.chunk = num_drones if (chunk is None and on_gpu) else min(chunk or DEFAULT_CHUNK, num_drones)
        self.state_rows = ops.zeros((kernel.STATE_ROWS, num_drones))
        self.param_rows = ops.zeros((kernel.PARAM_ROWS, num_drones))
        self.multipliers = ParameterMultipliers.ones(num_drones)
        self.nominal = True  # bookkeeping for callers that switch between nominal and randomized parameters
        self.param_rows[:] = ops.asarray(kernel.parameter_rows(params, None, dt, num_drones))
        limit = np.asarray(params.rate_integral_limit, dtype=np.float64).reshape(3, 1) / dt
        self._integral_limit = ops.asarray(limit)
        # One scratch buffer shared by the chunks (they run one after the other; nothing in it persists).
        scratch = ops.zeros((kernel.SCRATCH_ROWS, self.chunk))
        self._views = []
        for start in range(0, num_drones, self.chunk):
            stop = min(start + self.chunk, num_drones)
            self._views.append(kernel.Views(ops, self.state_rows[:, start:stop],
                                            self.param_rows[:, start:stop], scratch[:, :stop - start],
                                            params, dt, self._integral_limit))
        rows = self.state_rows
        self.state = QuadrotorState(pos=rows[kernel.S_POS].T, quat=rows[kernel.S_QUAT].T,
                                    vel=rows[kernel.S_VEL].T, omega=rows[kernel.S_OMEGA].T,
                                    rotor=rows[kernel.S_ROTOR].T)
        self.state_rows[kernel.S_QW] = 1.0
        self._prepare()

    def _prepare(self) -> None:
        """Recompute the derived state rows of every chunk."""
        for views in self._views:
            kernel.prepare_rows(views)

    def write_state(self, index: Any, state: QuadrotorState) -> None:
        """Put ``state`` into the drones ``index`` (int index array); clears their PID memory."""
        ops, rows = self.ops, self.state_rows
        if state.num_drones != int(index.shape[0]):
            raise ValueError(f"states have {state.num_drones} drones, the mask selects {int(index.shape[0])}")
        quat = ops.asarray(state.quat)
        norm = (quat * quat).sum(1, keepdims=True) ** 0.5
        if not ops.all_finite(norm) or bool((norm < 1e-6).any()):
            raise ValueError("QuadrotorState.quat rows must be finite and non-zero")
        omega = ops.asarray(state.omega)
        rows[kernel.S_POS, index] = ops.asarray(state.pos).T
        rows[kernel.S_QUAT, index] = (quat / norm).T
        rows[kernel.S_VEL, index] = ops.asarray(state.vel).T
        rows[kernel.S_OMEGA, index] = omega.T
        rows[kernel.S_ROTOR, index] = ops.asarray(state.rotor).clip(0.0, self.params.omega_max).T
        rows[kernel.S_INTEGRAL, index] = 0.0
        rows[kernel.S_PREV_EXT.start:kernel.S_PREV_EXT.start + 3, index] = omega.T
        rows[kernel.S_PREV_EXT.start + 3:kernel.S_PREV_EXT.stop, index] = omega[:, 0:2].T
        rows[kernel.S_OMEGA_CMD, index] = 0.0
        rows[kernel.S_ROTOR_SQ_CMD, index] = 0.0
        self._prepare()

    def write_multipliers(self, index: Any, multipliers: ParameterMultipliers) -> None:
        """Give the drones ``index`` the parameters nominal * ``multipliers``."""
        count = int(index.shape[0])
        if multipliers.num_drones != count:
            raise ValueError(f"multipliers have {multipliers.num_drones} drones, the mask selects {count}")
        host_index = np.asarray(index.cpu() if hasattr(index, "cpu") else index)
        merged = {name: getattr(self.multipliers, name).copy() for name in _MULTIPLIER_NAMES}
        for name in _MULTIPLIER_NAMES:
            merged[name][host_index] = getattr(multipliers, name)
        self.multipliers = ParameterMultipliers(**merged)
        rows = kernel.parameter_rows(self.params, multipliers, self.dt, count)
        self.param_rows[:, index] = self.ops.asarray(rows)

    def set_commands(self, omega_cmd: Any, thrust_cmd: Any) -> None:
        """Hold body-rate commands (N, 3) and collective thrust commands (N,) for the next steps."""
        rows = self.state_rows
        rows[kernel.S_OMEGA_CMD] = omega_cmd.T
        self.ops.mul(self.param_rows[kernel.P_INV_4KETA], thrust_cmd, out=rows[kernel.S_ROTOR_SQ_CMD])

    def run_controlled(self, substeps: int) -> None:
        """Advance ``substeps`` physics steps with the rate PID closing the loop at every step."""
        gyro_products, rate_pid, physics = kernel.gyro_products, kernel.rate_pid, kernel.physics
        for views in self._views:
            for _ in range(substeps):
                gyro_products(views)
                rate_pid(views)
                physics(views)

    def run_open_loop(self, rotor_cmd: Any) -> None:
        """Advance one physics step under rotor speed commands (N, 4), clamped to [0, omega_max]."""
        start = 0
        for views in self._views:
            width = views.cmd.shape[1]
            self.ops.clip(rotor_cmd[start:start + width].T, 0.0, self.params.omega_max, out=views.cmd)
            kernel.gyro_products(views)
            kernel.physics(views)
            start += width


_MULTIPLIER_NAMES = ("mass", "inertia", "k_eta", "k_m", "tau_mot", "aero_drag", "rate_kp", "rate_ki",
                     "rate_kd")
