"""``QuadrotorSim``: the batched simulator a game uses (policy 50 Hz, rate PID and physics 500 Hz)."""

from __future__ import annotations

from typing import Any

import numpy as np

from skyduel.dynamics.actions import action_to_command
from skyduel.dynamics.backend import ArrayOps, get_ops
from skyduel.dynamics.engine import Engine
from skyduel.dynamics.params import QuadrotorParams
from skyduel.dynamics.randomization import ParameterMultipliers, Randomization
from skyduel.dynamics.state import QuadrotorState

__all__ = ["QuadrotorSim"]


class QuadrotorSim:
    """N quadrotors under body-rate/thrust actions, stepped together on numpy or torch.

    ``step(actions)`` maps actions (N, 4) in [-1, 1] (clamped) through ``action_to_command`` and runs
    ``substeps = physics_hz // policy_hz`` physics steps, each one rate PID + allocation + eq. (1).
    ``state`` is a live ``QuadrotorState`` whose arrays are views of the simulator's buffers (read-only by
    contract: change drones with ``reset``). ``reset(mask, states, multipliers=None)`` puts the drones
    where ``mask`` is true into ``states`` (mask.sum() rows), clears their PID memory and, when
    randomization is enabled, draws them new parameters from the simulator's generator (or uses the given
    ``multipliers``, which are applied even with randomization off). New simulators start level and at
    rest at the origin with the rotors at the nominal hover speed.
    """

    def __init__(self, num_drones: int, params: QuadrotorParams | None = None,
                 randomization: Randomization | None = None, seed: int | np.random.Generator | None = None, *,
                 backend: str = "numpy", device: Any = "cpu", dtype: str = "float32", physics_hz: int = 500,
                 policy_hz: int = 50, chunk: int | None = None) -> None:
        """Build the simulator; ``chunk`` (drones per inner loop) defaults to 4096 on the CPU, N on a GPU."""
        if int(num_drones) != num_drones or num_drones < 1:
            raise ValueError(f"num_drones must be a positive integer, got {num_drones!r}")
        if physics_hz <= 0 or policy_hz <= 0 or physics_hz % policy_hz != 0:
            raise ValueError(f"physics_hz ({physics_hz}) must be a positive multiple of policy_hz "
                             f"({policy_hz})")
        self.params = params if params is not None else QuadrotorParams.crazyflie_brushless()
        self.randomization = randomization if randomization is not None else Randomization.none()
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.ops: ArrayOps = get_ops(backend, device, dtype)
        self.physics_hz = int(physics_hz)
        self.policy_hz = int(policy_hz)
        self.substeps = self.physics_hz // self.policy_hz
        self.physics_dt = 1.0 / self.physics_hz
        self.policy_dt = 1.0 / self.policy_hz
        self._engine = Engine(int(num_drones), self.params, self.physics_dt, self.ops, chunk)
        hover = QuadrotorState.at_rest(np.zeros((num_drones, 3)), self.params.hover_rotor_speed)
        self.reset(None, hover)

    @property
    def num_drones(self) -> int:
        """The number of drones N."""
        return self._engine.num_drones

    @property
    def backend(self) -> str:
        """"numpy" or "torch"."""
        return self.ops.backend

    @property
    def state(self) -> QuadrotorState:
        """The live state (views of the simulator's buffers; treat as read-only)."""
        return self._engine.state

    @property
    def multipliers(self) -> ParameterMultipliers:
        """The per-drone parameter multipliers in use (numpy, N rows)."""
        return self._engine.multipliers

    def step(self, actions: Any) -> QuadrotorState:
        """Advance one policy step under actions (N, 4) in [-1, 1]; returns the live state."""
        actions = self.ops.asarray(actions)
        shape = tuple(actions.shape)
        if shape != (self.num_drones, 4):
            raise ValueError(f"actions must have shape ({self.num_drones}, 4), got {shape}")
        if not self.ops.all_finite(actions):
            raise ValueError("actions contain NaN or infinite values")
        omega_cmd, thrust_cmd = action_to_command(actions, self.params)
        return self.step_commands(omega_cmd, thrust_cmd)

    def step_commands(self, omega_cmd: Any, thrust_cmd: Any) -> QuadrotorState:
        """Advance one policy step under body-rate (N, 3) [rad/s] and collective thrust (N,) [N] commands.

        No clamping to the action limits here (the allocation still clamps each rotor to its range): this
        is the entry point for controllers such as the cascaded velocity/position controller.
        """
        omega_cmd = self.ops.asarray(omega_cmd)
        thrust_cmd = self.ops.asarray(thrust_cmd)
        num = self.num_drones
        if tuple(omega_cmd.shape) != (num, 3) or tuple(thrust_cmd.shape) != (num,):
            raise ValueError(f"omega_cmd must have shape ({num}, 3) and thrust_cmd ({num},), got "
                             f"{tuple(omega_cmd.shape)} and {tuple(thrust_cmd.shape)}")
        self._engine.set_commands(omega_cmd, thrust_cmd)
        self._engine.run_controlled(self.substeps)
        return self._engine.state

    def reset(self, mask: Any, states: QuadrotorState,
              multipliers: ParameterMultipliers | None = None) -> None:
        """Put the drones where ``mask`` (N,) is true (None: all) into ``states``; clears their PID memory."""
        num = self.num_drones
        if mask is None:
            index = self.ops.arange(num)
        else:
            if tuple(mask.shape) != (num,):
                raise ValueError(f"mask must have shape ({num},), got {tuple(mask.shape)}")
            index = self.ops.index(mask, num)
        count = int(index.shape[0])
        if states.num_drones != count:
            raise ValueError(f"states have {states.num_drones} drones but the mask selects {count}")
        if count == 0:
            return
        self._engine.write_state(index, states)
        if multipliers is None and self.randomization.enabled:
            multipliers = self.randomization.sample(count, self.rng)
        if multipliers is not None:
            self._engine.write_multipliers(index, multipliers)
