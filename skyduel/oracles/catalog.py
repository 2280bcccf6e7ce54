"""The built-in handcrafted policies, registered by name (MPC factories import CasADi only when called)."""

from __future__ import annotations

from typing import Any

import skyduel.oracles.heldout  # noqa: F401  (registers the held-out pool)
from skyduel.oracles.apf import APFEvader
from skyduel.oracles.frpn import FRPNPursuer, PurePursuit
from skyduel.oracles.registry import register_policy
from skyduel.oracles.trajectories import PathKind, TrajectoryEvader
from skyduel.policy import Policy, Role

__all__ = ["TRAJECTORY_EVADERS", "TRAJECTORY_PATH_EVADERS"]

TRAJECTORY_PATH_EVADERS: tuple[str, ...] = ("hover", "circle", "lemniscate")
"""The registered trajectory evaders that fly one path kind each (a cross-method comparison plays them)."""
TRAJECTORY_EVADERS: tuple[str, ...] = (*TRAJECTORY_PATH_EVADERS, "trajectories")
"""Every registered trajectory evader (the paths and their per-game mix): the "P vs traj." score pools a
pursuer's games against those of them that were played."""

register_policy("frpn", Role.PURSUER, "FRPN pursuer (G=5, W=0.2), eq. (FRPN)")(FRPNPursuer)
register_policy("pure_pursuit", Role.PURSUER, "pure pursuit at 1 m/s (test opponent)")(PurePursuit)
register_policy("apf", Role.EVADER, "artificial-potential-field evader")(APFEvader)


@register_policy("hover", Role.EVADER, "evader hovering at its spawn point")
def _hover(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """Hover evader."""
    return TrajectoryEvader(num_envs, config, seed, kinds=(PathKind.HOVER,), name="hover", **kwargs)


@register_policy("circle", Role.EVADER, "evader on a sampled circle/ellipse")
def _circle(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """Circle evader."""
    return TrajectoryEvader(num_envs, config, seed, kinds=(PathKind.CIRCLE,), name="circle", **kwargs)


@register_policy("lemniscate", Role.EVADER, "evader on a sampled figure-eight")
def _lemniscate(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """Lemniscate evader."""
    return TrajectoryEvader(num_envs, config, seed, kinds=(PathKind.LEMNISCATE,), name="lemniscate", **kwargs)


@register_policy("trajectories", Role.EVADER, "per-game uniform mix of hover, circle and lemniscate")
def _trajectories(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """Mixed trajectory evader."""
    kinds = (PathKind.HOVER, PathKind.CIRCLE, PathKind.LEMNISCATE)
    return TrajectoryEvader(num_envs, config, seed, kinds=kinds, name="trajectories", **kwargs)


@register_policy("mpc_pursuer", Role.PURSUER, "CasADi point-mass MPC minimizing predicted distance")
def _mpc_pursuer(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """MPC pursuer."""
    from skyduel.oracles.mpc import MPCPolicy

    return MPCPolicy(num_envs, config, seed, role=Role.PURSUER, **kwargs)


@register_policy("mpc_evader", Role.EVADER, "CasADi point-mass MPC maximizing predicted distance")
def _mpc_evader(num_envs: int | None, config: Any | None, seed: int | None, **kwargs: Any) -> Policy:
    """MPC evader."""
    from skyduel.oracles.mpc import MPCPolicy

    return MPCPolicy(num_envs, config, seed, role=Role.EVADER, **kwargs)
