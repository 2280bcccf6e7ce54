"""Policy producers: the PPO learner (``skyduel.oracles.ppo``) and the handcrafted pursuers and evaders.

Handcrafted policies (FRPN, trajectory evaders, APF, MPC) are built by name with ``make_policy`` and
wrapped as fixed oracles with ``FixedOracle``. Oracles are built by name with ``make_oracle`` (``ppo``,
``imitation:<teacher>``, ``frozen:<policy>``, or one registered with ``register_oracle`` or installed as an
entry point, ``skyduel.plugins``); the built-in ones register on import of this package. Neither torch
nor the PPO subpackage is imported here.
"""

from skyduel.oracles import best_responses  # noqa: F401  (registers the built-in oracles where defined)
from skyduel.oracles.apf import APFEvader
from skyduel.oracles.base import Arena, HandcraftedPolicy, ObservationView, decode_observation
from skyduel.oracles.catalog import TRAJECTORY_EVADERS, TRAJECTORY_PATH_EVADERS  # registers the built-ins
from skyduel.oracles.fixed import FixedOracle, fixed_oracle
from skyduel.oracles.frpn import FRPNPursuer, PurePursuit, frpn_velocity
from skyduel.oracles.registry import (
    OracleContext,
    make_oracle,
    make_policy,
    oracle_entries,
    oracle_entry,
    oracle_names,
    policy_entry,
    policy_names,
    register_oracle,
    register_policy,
)
from skyduel.oracles.stored import StoredMember
from skyduel.oracles.trajectories import PathKind, TrajectoryEvader

# CasADi loads on use; ``play_matchup`` lives with the matchup-play engine in ``skyduel.game``.
_LAZY = {"MPCConfig": "skyduel.oracles.mpc", "MPCPolicy": "skyduel.oracles.mpc",
         "MatchupResult": "skyduel.game.matchups", "play_matchup": "skyduel.game.matchups"}


def __getattr__(name: str) -> object:
    """Import the CasADi-based MPC names and the matchup summary on first use."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'skyduel.oracles' has no attribute {name!r}")

__all__ = [
    "TRAJECTORY_EVADERS",
    "TRAJECTORY_PATH_EVADERS",
    "APFEvader",
    "Arena",
    "FRPNPursuer",
    "FixedOracle",
    "HandcraftedPolicy",
    "MPCConfig",
    "MPCPolicy",
    "MatchupResult",
    "ObservationView",
    "OracleContext",
    "PathKind",
    "PurePursuit",
    "StoredMember",
    "TrajectoryEvader",
    "decode_observation",
    "fixed_oracle",
    "frpn_velocity",
    "make_oracle",
    "make_policy",
    "oracle_entries",
    "oracle_entry",
    "oracle_names",
    "play_matchup",
    "policy_entry",
    "policy_names",
    "register_oracle",
    "register_policy",
]
