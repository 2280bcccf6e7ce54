"""Policy producers: the PPO learner (``skyduel.oracles.ppo``) and the handcrafted pursuers and evaders.

Handcrafted policies (FRPN, trajectory evaders, APF, MPC) are built by name with ``make_policy`` and
wrapped as fixed oracles with ``FixedOracle``. Neither torch nor the PPO subpackage is imported here.
"""

from skyduel.oracles import catalog as _catalog  # noqa: F401  (registers the built-in policies)
from skyduel.oracles.apf import APFEvader
from skyduel.oracles.base import Arena, HandcraftedPolicy, ObservationView, decode_observation
from skyduel.oracles.fixed import FixedOracle, fixed_oracle
from skyduel.oracles.frpn import FRPNPursuer, PurePursuit, frpn_velocity
from skyduel.oracles.registry import make_policy, policy_entry, policy_names, register_policy
from skyduel.oracles.trajectories import PathKind, TrajectoryEvader

__all__ = [
    "APFEvader",
    "Arena",
    "FRPNPursuer",
    "FixedOracle",
    "HandcraftedPolicy",
    "ObservationView",
    "PathKind",
    "PurePursuit",
    "TrajectoryEvader",
    "decode_observation",
    "fixed_oracle",
    "frpn_velocity",
    "make_policy",
    "policy_entry",
    "policy_names",
    "register_policy",
]
