"""The run configuration: method (meta-solver and population mode), generations, budgets, evaluation.

``RunConfig`` composes everything one population-training run needs into a single frozen dataclass of
typed, nested configs that round-trips through TOML: ``game`` is a ``GameConfig``, ``ppo`` a ``PPOConfig``
(its TOML table overrides the ``ppo_preset``; the run's top-level ``num_envs`` and ``device`` are the
learner's), ``method.meta_solver`` the meta-solver registry's own dataclass (``Hedge(gamma, eta)``, ...).
Every range is declared on its field and checked by ``skyduel.config``; bad keys name their dotted path.
This module imports no torch (``PPOConfig`` lives in the torch-free ``skyduel.oracles.ppo_config``).
Methods are presets over one runner (paper, Sec. "Population-Based Training"; ``MethodConfig`` and the
presets live in ``skyduel.runner.method_config``, re-exported here):

- ``amspbh``: Hedge sampling, gamma_h 0.7, eta_h 2 (eq. 2), full populations.
- ``amspb``: uniform sampling over the full populations (the eta_h = 0 fictitious-play case).
- ``amsdrl``: the latest opponent only, including the current generation's counterpart (sequential).
- any registered meta-solver name (``nash``, ``prd``, ``rm``, ``alpharank``, ...), full populations.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from skyduel import config as config_io
from skyduel.config import Checked, bounded, choice
from skyduel.egta.adaptive import AdaptiveEvaluationConfig
from skyduel.egta.deployable import AGENT_CANDIDATES
from skyduel.egta.oracle import OpponentMode
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.game.config import GameConfig
from skyduel.oracles.imitation_config import ImitationConfig
from skyduel.oracles.ppo_config import PRESETS as PPO_PRESETS
from skyduel.oracles.ppo_config import PPOConfig
from skyduel.oracles.ppo_config import preset as ppo_preset
from skyduel.plugins import load_plugins
from skyduel.runner.method_config import METHOD_PRESETS, MethodConfig, known_meta_solvers, method_preset
from skyduel.runner.oracle_config import OracleConfig, move_oracle_keys, renamed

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


# The held-out pool (skyduel.oracles.heldout.HELDOUT_POOL, evaders then pursuers) that the quick default's
# final evaluation plays, written out so that this module imports no policy; tests/runner/test_heldout_run.py
# checks that the two agree.
HELDOUT_OPPONENTS = ("jink", "sidestep", "wall_runner", "pure_pursuit_fast", "intercept")


def known_policies() -> tuple[str, ...]:
    """Return the registered handcrafted policy names (built-in, entry points, plugin modules)."""
    from skyduel.oracles import policy_names

    return tuple(policy_names())


def _with_sources(known: tuple[str, ...]) -> str:
    """The known policy names, each with where it was registered (``frpn (built-in)``)."""
    from skyduel.oracles import policy_entry

    return ", ".join(f"{name} ({policy_entry(name).source})" for name in known)


@dataclasses.dataclass(frozen=True)
class PretrainConfig(Checked):
    """Generation 0: each role is pretrained against handcrafted opponents (paper, Population training)."""

    config_label: ClassVar[str] = "pretrain."

    pursuer_opponents: tuple[str, ...] = ("trajectories",)
    """Handcrafted evaders the generation-0 pursuer trains against (and that stay evader members)."""
    evader_opponents: tuple[str, ...] = ("frpn",)
    """Handcrafted pursuers the generation-0 evader trains against (and that stay pursuer members)."""
    frames: int = bounded(0, 0)
    """Frames of pretraining per role; 0 means the same budget as one generation (``frames_per_oracle``)."""
    def __post_init__(self) -> None:
        """Check the declared ranges, that each role has opponents and that every name is a known policy
        outside the held-out pool."""
        from skyduel.oracles.heldout import check_not_heldout

        super().__post_init__()
        known = known_policies()
        for field in ("pursuer_opponents", "evader_opponents"):
            names = getattr(self, field)
            if not names:
                raise ConfigError(f"pretrain.{field}: needs at least one handcrafted opponent")
            for name in names:
                if name not in known:
                    raise UnknownNameError(f"pretrain.{field}: unknown policy {name!r}; "
                                           f"known: {_with_sources(known)}")
            check_not_heldout(f"pretrain.{field}", names)  # the held-out pool never trains


@dataclasses.dataclass(frozen=True)
class EvaluationConfig(Checked):
    """Episode budgets of the per-generation and final evaluations (paper, Population training)."""

    config_label: ClassVar[str] = "evaluation."

    training_episodes: int = bounded(600, 1)
    """Episodes per matchup before each generation, under training conditions (randomization on)."""
    final_episodes: int = bounded(1024, 1)
    """Episodes per matchup of the final evaluation (evaluation spawn, nominal dynamics, deterministic)."""
    final_opponents: tuple[str, ...] = ("hover", "circle", "lemniscate", "apf", "frpn")
    """Handcrafted policies the final members also meet in the final evaluation (the held-out pool,
    ``HELDOUT_OPPONENTS``, may be among them: evaluation only, never in a mixture)."""
    num_envs: int = bounded(1024, 1)
    """Games simulated at once by the evaluation engine."""
    agent_candidates: str = choice("population", *AGENT_CANDIDATES)
    """Which members the run's deployable agents may deploy (``skyduel.egta.deployable``): ``population``
    (PSRO's Nash over each final population, handcrafted pretraining opponents included) or ``learned``
    (each role's maximin over the members the run trained, against the whole opposite population)."""
    agent_tolerance: float = bounded(0.0, 0.0, 0.99)
    """How much of its maximin worst case each deployable agent (the run's and the hardened one) gives up
    for entropy (``skyduel.egta.deployable``): 0 (the default) deploys the linear program's maximin
    mixture; a positive value the maximum-entropy mixture within it of that worst case. It chooses the
    output only: the hardening's exploiters train against the exact maximin either way."""
    trajectory_plots: int = bounded(3, 0)
    """Representative engagements drawn as top-view trajectories in the report (0: none)."""
    hardening_rounds: int = bounded(0, 0)
    """Rounds of hardening after the deployable agents (``skyduel.runner.hardening``, as ``skyduel harden``
    does): each trains one fresh exploiter of ``frames_per_oracle`` frames per role in
    ``hardening_roles`` against that role's agent and re-solves its mixture over the same population; the
    hardened agents go to ``RUN/agents/<role>-hardened``. 0 (the default, the paper): none."""
    hardening_roles: tuple[str, ...] = ("pursuer", "evader")
    """The agents hardened when ``hardening_rounds`` > 0."""
    hardening_exploiters: int = bounded(1, 1)
    """Fresh exploiters per hardening round and role, trained at once on the run's workers against the same
    mixture (different seeds); all of them join the opponents before the mixture is solved again."""
    adaptive: AdaptiveEvaluationConfig | None = None
    """Adaptive evaluation (``[evaluation.adaptive]``, ``skyduel.egta.adaptive``): instead of a fixed
    ``training_episodes`` / ``final_episodes`` per matchup, play rounds and give the next round's episodes
    to the matchups whose interval still overlaps a decision, up to ``budget_per_matchup`` on average.
    None (the default): the fixed protocol."""

    def __post_init__(self) -> None:
        """Check the declared ranges and the handcrafted names."""
        super().__post_init__()
        roles = ("pursuer", "evader")
        if not self.hardening_roles or any(role not in roles for role in self.hardening_roles) \
                or len(set(self.hardening_roles)) != len(self.hardening_roles):
            raise ConfigError(f"evaluation.hardening_roles: give pursuer and/or evader once each, got "
                              f"{list(self.hardening_roles)}")
        known = known_policies()
        for name in self.final_opponents:
            if name not in known:
                raise UnknownNameError(f"evaluation.final_opponents: unknown policy {name!r}; "
                                       f"known: {_with_sources(known)}")


TOP_LEVEL_PPO_KEYS = {"num_envs": "num_envs", "device": "device", "frames": "frames_per_oracle"}
"""``PPOConfig`` fields the run sets at its top level (the ``ppo`` table may repeat only their value)."""


@dataclasses.dataclass(frozen=True)
class RunConfig(Checked):
    """One population-training run: method, generations, oracle budgets, game/PPO settings, evaluation."""

    method: MethodConfig = dataclasses.field(default_factory=MethodConfig)
    """Meta-solver and opponent mode (see ``method_preset``)."""
    generations: int = bounded(13, 0)
    """Generations K after generation 0 (paper: K = 13); 0 runs the pretraining alone (both roles' oracles
    against the handcrafted opponents, then the final evaluation: a learning test per role)."""
    frames_per_oracle: int = bounded(50_000_000, 1)
    """Environment frames of PPO per oracle and generation (paper: 50M)."""
    num_envs: int = bounded(6144, 1)
    """Parallel environments of PPO training (paper: 6144); also ``ppo.num_envs``."""
    seed: int = bounded(0, 0)
    """Seed of the whole run; every step derives its own seed from it."""
    world: str = choice("quadrotor", "quadrotor", "toy")
    """The world the run trains in: ``quadrotor`` (the paper's game) or ``toy`` (a fast analytic stand-in
    for tests); the key was ``backend`` before."""
    device: str = "cpu"
    """Torch device of training and evaluation (``cpu``, ``cuda``); also ``ppo.device``."""
    pretrain: PretrainConfig = dataclasses.field(default_factory=PretrainConfig)
    """Generation-0 seeding."""
    oracles: OracleConfig = dataclasses.field(default_factory=OracleConfig)
    """Each role's oracle (by registered name)."""
    evaluation: EvaluationConfig = dataclasses.field(default_factory=EvaluationConfig)
    """Evaluation budgets."""
    ppo_preset: str = choice("paper", "paper", "cpu")
    """``PPOConfig`` preset (``paper`` or ``cpu``) that the TOML ``ppo`` table overrides and that ``ppo``
    defaults to."""
    ppo: PPOConfig | None = None
    """The PPO learner's settings; None (the default) is the ``ppo_preset``. Its ``num_envs``, ``device``
    and ``frames`` are always the run's top-level ``num_envs``, ``device`` and ``frames_per_oracle``."""
    game: GameConfig = dataclasses.field(default_factory=GameConfig)
    """The game's settings (the paper's by default)."""
    plugins: tuple[str, ...] = ()
    """Modules imported before anything is built, in this process, in every worker and on Ray (e.g.
    ``["mypackage.oracles"]``): code that registers oracles, meta-solvers or policies without being an
    installed package (``skyduel.plugins``). They must be importable: on ``PYTHONPATH`` or installed."""

    def __post_init__(self) -> None:
        """Check the declared ranges; resolve ``ppo`` (None: the preset) and give it the top-level keys.

        ``ppo`` and ``game`` may also be given as tables (mappings), read as in TOML.
        """
        super().__post_init__()
        load_plugins(_plugin_names(self.plugins))
        ppo = self.ppo if self.ppo is not None else ppo_preset(self.ppo_preset)
        owned = {key: getattr(self, top_level) for key, top_level in TOP_LEVEL_PPO_KEYS.items()}
        if isinstance(ppo, Mapping):
            top = {top_level: owned[key] for key, top_level in TOP_LEVEL_PPO_KEYS.items()}
            ppo = config_io.from_dict(PPOConfig, _ppo_table(ppo, self.ppo_preset, top), "ppo")
        if any(getattr(ppo, key) != value for key, value in owned.items()):
            ppo = dataclasses.replace(ppo, **owned)
        object.__setattr__(self, "ppo", ppo)
        if isinstance(self.game, Mapping):
            object.__setattr__(self, "game", config_io.from_dict(GameConfig, self.game, "game"))
        fence = self.oracles.geofence
        if fence is not None and tuple(fence.arena_size) != tuple(self.game.arena_size):
            raise ConfigError(f"oracles.geofence.arena_size {tuple(fence.arena_size)} differs from "
                              f"game.arena_size {tuple(self.game.arena_size)}: the filter would brake "
                              "before walls that are not there")

    @classmethod
    def resolve_table(cls, data: Mapping[str, Any], path: str = "") -> dict[str, Any]:
        """Expand a run TOML table before its keys are checked.

        ``method = "name"`` is that preset; the ``ppo`` table overrides ``ppo_preset``; a key the run sets
        at its top level (``ppo.num_envs``) is refused unless it repeats that value, as a saved config.toml
        (resolved, every default written out) does. Files written before ``[oracles]`` load too.
        """
        data = move_oracle_keys(renamed(dict(data), "backend", "world"))
        load_plugins(_plugin_names(data.get("plugins", ()), _join(path, "plugins")))  # before [oracles]
        method = data.get("method")
        if isinstance(method, str):
            data["method"] = config_io.to_dict(method_preset(method))
        elif isinstance(method, Mapping):
            data["method"] = MethodConfig.resolve_table(method, _join(path, "method"))
        table, name = data.get("ppo"), data.get("ppo_preset", "paper")
        if isinstance(table, Mapping) and name in PPO_PRESETS:
            defaults = {field.name: field.default for field in dataclasses.fields(cls)}
            data["ppo"] = _ppo_table(table, name, {**defaults, **data}, _join(path, "ppo"))
        return data

    @property
    def pretrain_frames(self) -> int:
        """Frames of generation-0 pretraining per role."""
        return self.pretrain.frames or self.frames_per_oracle

    @classmethod
    def from_toml(cls, path: str | Path) -> RunConfig:
        """Load a run config; a ``method = "name"`` string expands to its preset."""
        return load_run_config(path)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> RunConfig:
        """Build a run config from a TOML-like mapping (see ``resolve_table``)."""
        return config_io.from_dict(cls, data)

    def to_toml(self) -> str:
        """Return the resolved config as TOML text (every default written out)."""
        return config_io.to_toml(self)

    def with_changes(self, **changes: Any) -> RunConfig:
        """Return a validated copy with top-level fields changed.

        ``ppo`` may be a ``PPOConfig`` or a table of overrides of ``ppo_preset``; changing ``ppo_preset``
        alone restarts ``ppo`` from that preset.
        """
        data = config_io.to_dict(self)
        if "ppo_preset" in changes and "ppo" not in changes:
            del data["ppo"]
        data.update({key: config_io.to_dict(value) if dataclasses.is_dataclass(value) else value
                     for key, value in changes.items()})
        if "ppo" in data and not isinstance(changes.get("ppo"), Mapping):  # the top level owns these keys
            data["ppo"] = {key: value for key, value in data["ppo"].items() if key not in TOP_LEVEL_PPO_KEYS}
        return config_io.from_dict(RunConfig, data)


def _ppo_table(table: Mapping[str, Any], preset: str, top: Mapping[str, Any],
               path: str = "ppo") -> dict[str, Any]:
    """The ``ppo`` table over its preset; a key the run's top level ``top`` sets must repeat its value."""
    for key, top_level in TOP_LEVEL_PPO_KEYS.items():
        if key in table and table[key] != top.get(top_level):
            raise ConfigError(f"{path}.{key}: set it as the run's top-level {top_level!r} instead")
    return {**config_io.to_dict(ppo_preset(preset)), **table}


def _plugin_names(value: Any, path: str = "plugins") -> tuple[str, ...]:
    """The ``plugins`` key as module names (a list of non-empty strings)."""
    if isinstance(value, str) or not isinstance(value, (list, tuple)):
        raise ConfigError(f"{path}: expected a list of module names, got {value!r}")
    for name in value:
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f"{path}: expected module names (strings), got {name!r}")
    return tuple(value)


def _join(path: str, key: str) -> str:
    """Join a dotted path and a key."""
    return f"{path}.{key}" if path else key


def load_run_config(path: str | Path) -> RunConfig:
    """Read a run config TOML file (``method`` may be a preset name; older files load as before)."""
    return config_io.from_dict(RunConfig, config_io.read_toml(path))


def quick_default(method: str = "amspbh", seed: int = 0) -> RunConfig:
    """Return the embedded quick default: small nets, two generations and a hardened pursuer agent: 17-19
    minutes on 2 idle CPU cores for the generations, then 8-14 for the hardening.

    Budgets: the ``cpu`` PPO preset ([128, 128] nets) on 512 games x 24 steps per rollout for the pursuer
    and 256 games for the evader (``oracles.evader_num_envs``: twice the updates per frame); generation 0
    is the pursuer cloned from FRPN by DAgger against the trajectory evaders (``imitation:frpn``, ~40 s;
    APF is not in the pursuer's pretraining, as in the paper, so it stays an unseen opponent) and
    fine-tuned by PPO kickstarted by FRPN, and the evader trained by PPO against FRPN, each 5M frames of
    PPO; two generations of 4M frames per role of plain PPO follow (13M frames per role). Every best
    response keeps the best of 16 checkpoints by ``mixture_then_worst`` selection (256 games per
    condition, training and evaluation spawn, tolerance 0.05; the two it ranks first play 512 more games
    each and are compared on both scorings), and its PPO update is compiled (``compile_update``). The two
    roles of a generation train at the same time in two worker processes (``skyduel run --workers``). 128
    episodes per matchup before each generation and 256 in the final evaluation, which also plays the
    held-out pool (``skyduel.oracles.heldout``: never trained against). The pursuer agent is then hardened
    in two rounds: each trains two fresh 4M-frame evaders at once (one per core, their own seeds) against
    its current mixture and re-solves the mixture over the same pursuers (``[evaluation] hardening_rounds``,
    ``hardening_exploiters``, ``RUN/agents/pursuer-hardened``).
    Why these choices, and the results they give, are in papers/amspbh/README.md.
    """
    final_opponents = (*EvaluationConfig().final_opponents, *HELDOUT_OPPONENTS)
    return RunConfig(
        method=method_preset(method),
        generations=2,
        frames_per_oracle=4_000_000,
        num_envs=512,
        seed=seed,
        # As in the paper (Population training): the pursuer pretrains against the trajectory evaders only,
        # so APF stays an unseen opponent of the final evaluation.
        pretrain=PretrainConfig(pursuer_opponents=("trajectories",), frames=5_000_000),
        oracles=OracleConfig(pursuer="imitation:frpn", evader_num_envs=256,
                             imitation=ImitationConfig(kickstart_steps=8, kickstart_members="first")),
        # The pursuer agent is hardened against fresh exploiters (skyduel.runner.hardening): the Nash of
        # the final populations deploys the last pursuer alone and a fresh evader escapes it in 0.90-1.00
        # of the games; hardened, 0.56-0.89 over six seeds, mean 0.72, FRPN 0.83 (papers/amspbh/README.md,
        # "Hardening the pursuer agent"). Two exploiters a round use the core one leaves idle: on seeds 0-2
        # a fresh exploiter's mean 0.85 -> 0.76, max 0.93 -> 0.83, at 1.08x the wall time ("Two exploiters
        # per hardening round").
        evaluation=EvaluationConfig(training_episodes=128, final_episodes=256, num_envs=4096,
                                    final_opponents=final_opponents, hardening_rounds=2,
                                    hardening_roles=("pursuer",), hardening_exploiters=2),
        ppo_preset="cpu",
        ppo=dataclasses.replace(PPOConfig.cpu(), compile_update=True, selection_points=16,
                                selection_games=256, selection_conditions=("training", "evaluation"),
                                selection_rule="mixture_then_worst", selection_tolerance=0.05,
                                selection_finalists=2, selection_final_games=512),
    )
