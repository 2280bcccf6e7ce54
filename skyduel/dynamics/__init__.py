"""Batched quadrotor simulator (eq. 1 of the AMSPBH paper): parameters, state, physics, rate PID, sim."""

from skyduel.dynamics.params import GRAVITY, QuadrotorParams
from skyduel.dynamics.state import QuadrotorState

__all__ = ["GRAVITY", "QuadrotorParams", "QuadrotorState"]
