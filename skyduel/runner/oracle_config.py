"""Which registered oracle makes each role's members (``[oracles]`` of a run config), and reading the keys
that configs written before ``[oracles]`` and ``world`` used."""

from __future__ import annotations

import dataclasses
from typing import Any

from skyduel.config import Checked, bounded
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.oracles.geofence_config import GeofenceConfig
from skyduel.oracles.imitation_config import ImitationConfig
from skyduel.policy import Role

__all__ = ["OracleConfig", "move_oracle_keys", "renamed"]


@dataclasses.dataclass(frozen=True)
class OracleConfig(Checked):
    """Which registered oracle makes each role's members (``skyduel.oracles.make_oracle``), every generation.

    ``ppo`` (the paper), ``imitation:<teacher>`` (a DAgger clone of a handcrafted ``teacher`` for the first
    member, then PPO kickstarted by it), ``frozen:<policy>`` (a handcrafted policy as a fixed member), or any
    oracle registered with ``skyduel.oracles.register_oracle``.
    """

    pursuer: str = "ppo"
    """The pursuer's oracle."""
    evader: str = "ppo"
    """The evader's oracle."""
    imitation: ImitationConfig = dataclasses.field(default_factory=ImitationConfig)
    """Settings of the ``imitation`` oracle (DAgger rounds, kickstarting)."""
    pursuer_num_envs: int = bounded(0, 0)
    """Games per PPO rollout of the pursuer's oracle; 0: the run's ``num_envs``."""
    evader_num_envs: int = bounded(0, 0)
    """Games per PPO rollout of the evader's oracle; 0: the run's ``num_envs``."""
    geofence: GeofenceConfig | None = None
    """The smooth geofence filter (``[oracles.geofence]``, ``skyduel.oracles.ppo.geofence``) on the learned
    members of ``geofence.roles``: it is in their actor while they train and wherever they fly. None
    (default): the paper's actors, no filter."""

    def geofence_for(self, role: str) -> GeofenceConfig | None:
        """The geofence of ``role``'s learned members, None when that role flies without one."""
        if self.geofence is None or Role(role).value not in self.geofence.roles:
            return None
        return self.geofence

    def of(self, role: str) -> str:
        """The oracle spec of ``role`` (``pursuer`` or ``evader``)."""
        return self.pursuer if Role(role) is Role.PURSUER else self.evader  # Role names a bad role

    def num_envs(self, role: str, default: int) -> int:
        """Games per PPO rollout of ``role``'s oracle (``default``: the run's ``num_envs``)."""
        own = self.pursuer_num_envs if Role(role) is Role.PURSUER else self.evader_num_envs
        return own or default

    def __post_init__(self) -> None:
        """Check the declared ranges; refuse unknown oracles and teachers or fixed policies of the other
        role."""
        super().__post_init__()
        for role in ("pursuer", "evader"):
            _check_oracle(f"oracles.{role}", getattr(self, role), role)


def _check_oracle(field: str, spec: str, role: str) -> None:
    """Refuse an unregistered oracle, or a handcrafted argument that plays the other role or is held out."""
    from skyduel.oracles import oracle_entry, policy_entry
    from skyduel.oracles.heldout import check_not_heldout

    try:
        entry, argument = oracle_entry(spec)
    except UnknownNameError as error:
        raise UnknownNameError(f"{field}: {error}") from None
    if entry.argument in ("teacher", "policy") and argument is not None:
        try:
            policy_role = policy_entry(argument).role.value
        except UnknownNameError as error:
            raise UnknownNameError(f"{field}: {error}") from None
        if policy_role != role:
            raise ConfigError(f"{field}: the {entry.argument} {argument!r} plays the {policy_role}, but this "
                              f"oracle makes {role} members")
        check_not_heldout(field, argument)  # a held-out teacher or frozen member would train


def renamed(data: dict[str, Any], old: str, new: str) -> dict[str, Any]:
    """Read a key under its earlier name ``old`` as ``new`` (both given: they must agree)."""
    if old not in data:
        return data
    value = data.pop(old)
    if new in data and data[new] != value:
        raise ConfigError(f"{old} and {new} disagree; keep only {new}")
    return {**data, new: value}


_MOVED_KEYS = {"pursuer_oracle": "pursuer", "evader_oracle": "evader", "imitation": "imitation"}


def move_oracle_keys(data: dict[str, Any]) -> dict[str, Any]:
    """Read configs written before ``[oracles]``: ``pretrain.pursuer_oracle``, ``pretrain.evader_oracle``
    and ``pretrain.imitation`` become ``oracles.pursuer``, ``oracles.evader`` and ``oracles.imitation``."""
    pretrain = data.get("pretrain")
    if not isinstance(pretrain, dict) or not set(pretrain) & set(_MOVED_KEYS):
        return data
    pretrain, oracles = dict(pretrain), dict(data.get("oracles") or {})
    for old, new in _MOVED_KEYS.items():
        if old in pretrain:
            value = pretrain.pop(old)
            if new in oracles and oracles[new] != value:
                raise ConfigError(f"pretrain.{old} and oracles.{new} disagree; keep only oracles.{new}")
            oracles[new] = value
    return {**data, "pretrain": pretrain, "oracles": oracles}
