"""``step``: one physics step of eq. (1) for a batch of drones under rotor speed commands."""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

from skyduel.dynamics.backend import namespace
from skyduel.dynamics.engine import Engine
from skyduel.dynamics.params import QuadrotorParams
from skyduel.dynamics.randomization import ParameterMultipliers
from skyduel.dynamics.state import QuadrotorState

__all__ = ["step"]

_ENGINES: OrderedDict[tuple, Engine] = OrderedDict()  # small cache: repeated calls reuse their buffers
_CACHE_SIZE = 8


def _engine(num: int, params: QuadrotorParams, dt: float, state: QuadrotorState) -> tuple[Engine, Any]:
    """Return a cached engine for this batch size, parameters, dt, backend, dtype and device."""
    ops = namespace(state.pos)
    key = (num, params, float(dt), ops.backend, ops.dtype_name, str(getattr(ops, "device", "cpu")))
    engine = _ENGINES.pop(key, None)
    if engine is None:
        engine = Engine(num, params, dt, ops, chunk=num)
    _ENGINES[key] = engine
    while len(_ENGINES) > _CACHE_SIZE:
        _ENGINES.popitem(last=False)
    return engine, ops


def step(state: QuadrotorState, params: QuadrotorParams, rotor_cmd: Any, dt: float,
         multipliers: ParameterMultipliers | None = None) -> QuadrotorState:
    """Advance ``state`` by ``dt`` seconds under rotor speed commands ``rotor_cmd`` (N, 4) [rad/s].

    Eq. (1) of the paper with the exact motor update and clamping to [0, omega_max]; commands outside
    that range are clamped and the quaternion is renormalized. ``multipliers`` (N rows) gives each drone
    its own parameters (nominal times multiplier), so a randomized batch steps in one call. Returns a new
    state on the backend, dtype and device of ``state.pos``; ``state`` is not modified. The integrator is
    described in ``skyduel.dynamics.kernel``. Buffers are cached per (N, params, dt, backend, dtype,
    device), so calls from several threads at once must not share a batch shape; for stepping many
    drones repeatedly, ``QuadrotorSim`` is much faster.
    """
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt!r}")
    num = state.num_drones
    shape = tuple(rotor_cmd.shape)
    if shape != (num, 4):
        raise ValueError(f"rotor_cmd must have shape ({num}, 4) to match the state, got {shape}")
    engine, ops = _engine(num, params, dt, state)
    index = ops.arange(num)
    engine.write_state(index, state)
    if multipliers is not None:
        engine.write_multipliers(index, multipliers)
        engine.nominal = False
    elif not engine.nominal:
        engine.write_multipliers(index, ParameterMultipliers.ones(num))
        engine.nominal = True
    engine.run_open_loop(ops.asarray(rotor_cmd))
    return engine.state.copy()
