"""Batched quadrotor simulator (eq. 1 of the AMSPBH paper): parameters, state, physics, rate PID, sim.

Public API:
- ``QuadrotorParams`` (nominal parameters, ``crazyflie_brushless()``), ``QuadrotorState`` (batched state).
- ``step(state, params, rotor_cmd, dt, multipliers=None)``: one physics step of eq. (1).
- ``action_to_command`` / ``command_to_action``: the paper's action mapping and its inverse.
- ``Randomization`` (Table I ranges) and ``ParameterMultipliers`` (per-drone multipliers).
- ``QuadrotorSim``: N drones under actions, rate PID and physics at 500 Hz, policy at 50 Hz.
- ``backend``: ``get_ops``/``namespace`` array helpers shared by numpy and torch.
- ``CascadeController``/``CascadeGains`` (``cascade.py``): velocity/position -> rates and thrust.
"""

from skyduel.dynamics.actions import action_to_command, command_to_action
from skyduel.dynamics.backend import get_ops, namespace
from skyduel.dynamics.cascade import CascadeController, CascadeGains, rotation_from_quaternion
from skyduel.dynamics.params import GRAVITY, QuadrotorParams
from skyduel.dynamics.physics import step
from skyduel.dynamics.randomization import ParameterMultipliers, Randomization
from skyduel.dynamics.sim import QuadrotorSim
from skyduel.dynamics.state import QuadrotorState

__all__ = [
    "GRAVITY",
    "CascadeController",
    "CascadeGains",
    "ParameterMultipliers",
    "QuadrotorParams",
    "QuadrotorSim",
    "QuadrotorState",
    "Randomization",
    "action_to_command",
    "command_to_action",
    "get_ops",
    "namespace",
    "rotation_from_quaternion",
    "step",
]
