"""The run configuration: method (meta-solver and population mode), generations, budgets, evaluation.

``RunConfig`` composes everything one population-training run needs into a single frozen dataclass that
round-trips through TOML. The game and PPO settings are kept as TOML tables (``game``, ``ppo``) and are
checked against ``GameConfig`` / ``PPOConfig`` by the quadrotor backend, so this module imports neither
torch nor the simulator. Methods are presets over one runner (paper, Sec. "Population-Based Training"):

- ``amspbh``: Hedge sampling, gamma_h 0.7, eta_h 2 (eq. 2), full populations.
- ``amspb``: uniform sampling over the full populations (the eta_h = 0 fictitious-play case).
- ``amsdrl``: the latest opponent only, including the current generation's counterpart (sequential).
- any registered meta-solver name (``nash``, ``prd``, ``rm``, ``alpharank``, ...), full populations.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from skyduel import config as config_io
from skyduel.egta.oracle import OpponentMode
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.oracles.imitation_config import ImitationConfig

__all__ = [
    "METHOD_PRESETS",
    "EvaluationConfig",
    "MethodConfig",
    "OpponentMode",
    "OracleConfig",
    "PretrainConfig",
    "RunConfig",
    "known_meta_solvers",
    "known_policies",
    "load_run_config",
    "method_preset",
    "quick_default",
]

# Meta-solver names the egta engineer's registry is specified to hold; the registry itself is asked
# first (``skyduel.meta_solvers``) and this list is only used while it is not importable.
_SPECIFIED_META_SOLVERS = ("uniform", "latest", "hedge", "nash", "prd", "rm", "alpharank")

# Handcrafted policy names of the oracles registry (issue: make_policy), used as a fallback list.
_SPECIFIED_POLICIES = ("frpn", "hover", "circle", "lemniscate", "trajectories", "apf",
                       "mpc_pursuer", "mpc_evader")


def known_meta_solvers() -> tuple[str, ...]:
    """Return the registered meta-solver names (the registry's, or the specified list before it lands)."""
    try:
        from skyduel import meta_solvers
    except ImportError:  # pragma: no cover - the package always exists
        return _SPECIFIED_META_SOLVERS
    names = getattr(meta_solvers, "names", None)
    if callable(names):
        return tuple(names())
    registry = getattr(meta_solvers, "REGISTRY", None)
    if isinstance(registry, dict) and registry:
        return tuple(sorted(registry))
    return _SPECIFIED_META_SOLVERS


def known_policies() -> tuple[str, ...]:
    """Return the handcrafted policy names (the oracles registry's, or the specified list)."""
    try:
        from skyduel import oracles
    except ImportError:  # pragma: no cover
        return _SPECIFIED_POLICIES
    names = getattr(oracles, "policy_names", None)
    if callable(names):
        return tuple(names())
    registry = getattr(oracles, "POLICIES", None)
    if isinstance(registry, dict) and registry:
        return tuple(sorted(registry))
    return _SPECIFIED_POLICIES


@dataclasses.dataclass(frozen=True)
class MethodConfig:
    """How opponent mixtures are formed: the meta-solver, its parameters and the opponent mode."""

    name: str = "amspbh"
    """Label of the method (a preset name or a custom one), used in reports."""
    meta_solver: str = "hedge"
    """Registered meta-solver name turning win rates into an opponent mixture."""
    params: dict[str, Any] = dataclasses.field(default_factory=lambda: {"gamma": 0.7, "eta": 2.0})
    """Keyword parameters of the meta-solver (Hedge: gamma, eta)."""
    opponents: OpponentMode = OpponentMode.POPULATION
    """Population (AMSPBH, AMSPB) or latest opponent incl. the same generation (AMSDRL)."""

    def __post_init__(self) -> None:
        """Refuse an unknown meta-solver and parameters its registry entry does not accept."""
        known = known_meta_solvers()
        if self.meta_solver not in known:
            raise UnknownNameError(f"method.meta_solver: unknown meta-solver {self.meta_solver!r}; "
                                   f"known: {', '.join(known)}")
        from skyduel import meta_solvers

        try:
            meta_solvers.get(self.meta_solver, **self.params)
        except (ConfigError, TypeError, ValueError) as error:
            raise ConfigError(f"method.params: {error}") from error


METHOD_PRESETS: dict[str, MethodConfig] = {}


def _register_presets() -> None:
    """Fill the preset table (called once at import)."""
    METHOD_PRESETS["amspbh"] = MethodConfig("amspbh", "hedge", {"gamma": 0.7, "eta": 2.0})
    METHOD_PRESETS["amspb"] = MethodConfig("amspb", "uniform", {})
    METHOD_PRESETS["amsdrl"] = MethodConfig("amsdrl", "latest", {}, OpponentMode.LATEST_SEQUENTIAL)


_register_presets()


def method_preset(name: str, **params: Any) -> MethodConfig:
    """Return the method preset ``name`` (amspbh, amspb, amsdrl) or a population method over a meta-solver.

    ``params`` override the meta-solver parameters (e.g. ``method_preset("amspbh", gamma=0.5, eta=1)``).
    """
    if name in METHOD_PRESETS:
        preset = METHOD_PRESETS[name]
        merged = {**preset.params, **params}
        return dataclasses.replace(preset, params=merged)
    if name in known_meta_solvers():
        return MethodConfig(name, name, dict(params))
    raise UnknownNameError(f"unknown method {name!r}; known: {', '.join(sorted(METHOD_PRESETS))} "
                           f"or a meta-solver: {', '.join(known_meta_solvers())}")


@dataclasses.dataclass(frozen=True)
class PretrainConfig:
    """Generation 0: each role is pretrained against handcrafted opponents (paper, Population training)."""

    pursuer_opponents: tuple[str, ...] = ("trajectories",)
    """Handcrafted evaders the generation-0 pursuer trains against (and that stay evader members)."""
    evader_opponents: tuple[str, ...] = ("frpn",)
    """Handcrafted pursuers the generation-0 evader trains against (and that stay pursuer members)."""
    frames: int = 0
    """Frames of pretraining per role; 0 means the same budget as one generation (``frames_per_oracle``)."""
    def __post_init__(self) -> None:
        """Check that each role has opponents and that every name is a known policy."""
        known = known_policies()
        for field in ("pursuer_opponents", "evader_opponents"):
            names = getattr(self, field)
            if not names:
                raise ConfigError(f"pretrain.{field}: needs at least one handcrafted opponent")
            for name in names:
                if name not in known:
                    raise UnknownNameError(f"pretrain.{field}: unknown policy {name!r}; "
                                           f"known: {', '.join(known)}")
        if self.frames < 0:
            raise ConfigError(f"pretrain.frames: {self.frames} must be >= 0")


@dataclasses.dataclass(frozen=True)
class OracleConfig:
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

    def of(self, role: str) -> str:
        """The oracle spec of ``role`` (``pursuer`` or ``evader``)."""
        return self.pursuer if str(role) == "pursuer" else self.evader

    def __post_init__(self) -> None:
        """Refuse unknown oracles and teachers or fixed policies of the other role."""
        for role in ("pursuer", "evader"):
            _check_oracle(f"oracles.{role}", getattr(self, role), role)


def _check_oracle(field: str, spec: str, role: str) -> None:
    """Refuse an unregistered oracle, or a handcrafted argument that plays the other role."""
    from skyduel.oracles import oracle_entry, policy_entry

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


_MOVED_KEYS = {"pursuer_oracle": "pursuer", "evader_oracle": "evader", "imitation": "imitation"}


def _move_oracle_keys(data: dict[str, Any]) -> dict[str, Any]:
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


@dataclasses.dataclass(frozen=True)
class EvaluationConfig:
    """Episode budgets of the per-generation and final evaluations (paper, Population training)."""

    training_episodes: int = 600
    """Episodes per matchup before each generation, under training conditions (randomization on)."""
    final_episodes: int = 1024
    """Episodes per matchup of the final evaluation (evaluation spawn, nominal dynamics, deterministic)."""
    final_opponents: tuple[str, ...] = ("hover", "circle", "lemniscate", "apf", "frpn")
    """Handcrafted policies the final members also meet in the final evaluation."""
    num_envs: int = 1024
    """Games simulated at once by the evaluation engine."""
    trajectory_plots: int = 3
    """Representative engagements drawn as top-view trajectories in the report (0: none)."""

    def __post_init__(self) -> None:
        """Validate the budgets and handcrafted names."""
        for field in ("training_episodes", "final_episodes", "num_envs"):
            if getattr(self, field) < 1:
                raise ConfigError(f"evaluation.{field}: {getattr(self, field)} must be >= 1")
        if self.trajectory_plots < 0:
            raise ConfigError(f"evaluation.trajectory_plots: {self.trajectory_plots} must be >= 0")
        known = known_policies()
        for name in self.final_opponents:
            if name not in known:
                raise UnknownNameError(f"evaluation.final_opponents: unknown policy {name!r}; "
                                       f"known: {', '.join(known)}")


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """One population-training run: method, generations, oracle budgets, game/PPO settings, evaluation."""

    method: MethodConfig = dataclasses.field(default_factory=MethodConfig)
    """Meta-solver and opponent mode (see ``method_preset``)."""
    generations: int = 13
    """Generations K after generation 0 (paper: K = 13)."""
    frames_per_oracle: int = 50_000_000
    """Environment frames of PPO per oracle and generation (paper: 50M)."""
    num_envs: int = 6144
    """Parallel environments of PPO training (paper: 6144)."""
    seed: int = 0
    """Seed of the whole run; every step derives its own seed from it."""
    backend: str = "quadrotor"
    """Environment backend: ``quadrotor`` (the paper's game) or ``toy`` (a fast stand-in for tests)."""
    device: str = "cpu"
    """Torch device of training and evaluation (``cpu``, ``cuda``)."""
    pretrain: PretrainConfig = dataclasses.field(default_factory=PretrainConfig)
    """Generation-0 seeding."""
    oracles: OracleConfig = dataclasses.field(default_factory=OracleConfig)
    """Each role's oracle (by registered name)."""
    evaluation: EvaluationConfig = dataclasses.field(default_factory=EvaluationConfig)
    """Evaluation budgets."""
    ppo_preset: str = "paper"
    """Base ``PPOConfig`` preset (``paper`` or ``cpu``) that the ``ppo`` table overrides."""
    ppo: dict[str, Any] = dataclasses.field(default_factory=dict)
    """Overrides of ``PPOConfig`` fields (checked by the quadrotor backend)."""
    game: dict[str, Any] = dataclasses.field(default_factory=dict)
    """Overrides of ``GameConfig`` fields (checked by the quadrotor backend)."""

    def __post_init__(self) -> None:
        """Validate ranges and names."""
        if self.generations < 1:
            raise ConfigError(f"generations: {self.generations} must be >= 1")
        if self.frames_per_oracle < 1:
            raise ConfigError(f"frames_per_oracle: {self.frames_per_oracle} must be >= 1")
        if self.num_envs < 1:
            raise ConfigError(f"num_envs: {self.num_envs} must be >= 1")
        if self.seed < 0:
            raise ConfigError(f"seed: {self.seed} must be >= 0")
        if self.backend not in ("quadrotor", "toy"):
            raise UnknownNameError(f"backend: unknown backend {self.backend!r}; known: quadrotor, toy")
        if self.ppo_preset not in ("paper", "cpu"):
            raise UnknownNameError(f"ppo_preset: unknown preset {self.ppo_preset!r}; known: paper, cpu")

    @property
    def pretrain_frames(self) -> int:
        """Frames of generation-0 pretraining per role."""
        return self.pretrain.frames or self.frames_per_oracle

    @classmethod
    def from_toml(cls, path: str | Path) -> RunConfig:
        """Load a run config; a ``method = "name"`` string expands to its preset."""
        return load_run_config(path)

    @classmethod
    def from_mapping(cls, data: dict[str, Any]) -> RunConfig:
        """Build a run config from a TOML-like mapping; a method given as a string expands to its preset."""
        data = _move_oracle_keys(dict(data))
        method = data.get("method")
        if isinstance(method, str):
            data["method"] = config_io.to_dict(method_preset(method))
        elif isinstance(method, dict) and "meta_solver" not in method and method.get("name"):
            base = config_io.to_dict(method_preset(method["name"]))
            params = {**base["params"], **method.get("params", {})}
            data["method"] = {**base, **method, "params": params}
        return config_io.from_dict(cls, data)

    def to_toml(self) -> str:
        """Return the resolved config as TOML text (every default written out)."""
        return config_io.to_toml(self)

    def with_changes(self, **changes: Any) -> RunConfig:
        """Return a validated copy with top-level fields changed."""
        return config_io.replace(self, **changes)


def load_run_config(path: str | Path) -> RunConfig:
    """Read a run config TOML file (``method`` may be a preset name)."""
    return RunConfig.from_mapping(config_io.read_toml(path))


def quick_default(method: str = "amspbh", seed: int = 0) -> RunConfig:
    """Return the embedded quick default: small nets, two generations, ~15 minutes on 2 CPU cores.

    Budgets: the ``cpu`` PPO preset ([128, 128] nets) on 512 games x 24 steps per rollout; generation 0 is
    the pursuer cloned from FRPN by DAgger against the trajectory and APF evaders (``imitation:frpn``,
    ~30 s) and the evader trained by PPO against FRPN, each then 5M frames of PPO; two generations of 4M
    frames per role follow (13M frames per role). The two roles of a generation train at the same time in
    two worker processes (``skyduel run --workers``). 128 episodes per matchup before each generation
    and 256 in the final evaluation. Why these choices, and the three-seed results they give, are in
    papers/amspbh/README.md.
    """
    return RunConfig(
        method=method_preset(method),
        generations=2,
        frames_per_oracle=4_000_000,
        num_envs=512,
        seed=seed,
        pretrain=PretrainConfig(pursuer_opponents=("trajectories", "apf"), frames=5_000_000),
        oracles=OracleConfig(pursuer="imitation:frpn", imitation=ImitationConfig(kickstart_steps=8)),
        evaluation=EvaluationConfig(training_episodes=128, final_episodes=256, num_envs=4096),
        ppo_preset="cpu",
        ppo={"selection_points": 4, "selection_games": 128,
             "selection_conditions": ["training", "evaluation"]},
    )
