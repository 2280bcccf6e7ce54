"""``PursuitEvasionEnv``: N parallel 1v1 pursuit-evasion games on one ``QuadrotorSim`` of 2N drones.

Drone rows ``0..N-1`` are the pursuers and ``N..2N-1`` the evaders (game ``g`` = drones ``g`` and
``g + N``). One ``step`` advances every game one policy step (10 physics substeps at the defaults), then
computes observations, rewards and outcomes for the whole batch with array operations, and restarts the
games that ended in the same call (the observation returned for them is the first of the new episode; the
last one of the old episode is in ``info["final_obs"]``).

Arrays returned by ``step`` are fresh every call (never reused buffers); when no game ended,
``info["final_obs"]`` holds the very arrays returned as ``obs``. ``info["episode"]`` has the keys
``skyduel.game.EPISODE_KEYS``, one row per game that ended (zero rows when none did), on the env's backend.
Domain randomization draws each restarting drone's Table I multipliers from the env's generator (seeded by
``seed`` / ``reset(seed=...)``), so spawns and parameters are reproducible.

A drone is out of bounds (b_t = 1) when its centre is outside the closed arena box
``GameConfig.arena_low .. arena_high`` after the step; capture is ``d_t <= r_c`` after the step; the
timeout is the ``horizon_steps``-th step (10 s). Outcomes follow the precedence in
``skyduel.game.outcome`` (capture first). A drone whose state stops
being finite (a NaN or inf arising in the physics) counts as out of bounds: its game ends as that drone's
violation, ``info["nan_reset"]`` marks the game, its rewards for that step are replaced by finite values
(``-kappa_b`` for the drone whose state broke, 0 for an opponent whose reward it made non-finite) and its
``final_obs`` rows hold the last finite observation, so no NaN leaves the environment (apart from
``info["episode"]["capture_closing_speed"]``, NaN by definition for episodes that did not end in capture).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from skyduel.dynamics import QuadrotorParams, QuadrotorSim, QuadrotorState
from skyduel.dynamics.backend import get_ops
from skyduel.dynamics.randomization import ParameterMultipliers, Randomization
from skyduel.game import _arrays
from skyduel.game.config import GameConfig
from skyduel.game.observation import OBS_DIM, observe_arrays
from skyduel.game.outcome import Outcome
from skyduel.game.rewards import capture_factor, closing_speed, evader_reward, pursuer_reward, regularizer
from skyduel.game.spawn import Condition, sample_spawn
from skyduel.game.statistics import EpisodeStatistics
from skyduel.policy import ROLES

__all__ = ["ACTION_DIM", "PursuitEvasionEnv"]

ACTION_DIM = 4
"""Length of one action vector (normalized roll, pitch, yaw rate and collective thrust)."""

StepResult = tuple[dict[str, Any], dict[str, Any], Any, Any, dict[str, Any]]
"""``(obs, rewards, terminated, truncated, info)`` of one ``PursuitEvasionEnv.step``."""

_ROLE_NAMES = tuple(str(role) for role in ROLES)  # ("pursuer", "evader"): the row order in the sim


def _finite_sum(array: Any) -> bool:
    """Cheap screen for NaN and inf: True when the sum of ``array`` is finite (then every entry is)."""
    return bool(_arrays.namespace(array).isfinite(array.sum()))


def _check_real_dtype(role: str, value: Any) -> None:
    """Raise ``ValueError`` unless ``value`` holds real numbers (not complex, bool, strings or objects)."""
    dtype = getattr(value, "dtype", None)
    if dtype is None:
        dtype = np.asarray(value).dtype
    if hasattr(dtype, "is_complex"):  # a torch dtype
        real = (dtype.is_floating_point or not (dtype.is_complex or dtype == _torch_bool()))
    else:
        real = np.issubdtype(dtype, np.integer) or np.issubdtype(dtype, np.floating)
    if not real:
        raise ValueError(f"actions['{role}'] must hold real numbers (float or int), got dtype {dtype}")


def _torch_bool() -> Any:
    """``torch.bool`` (torch is imported only when a tensor was given)."""
    import torch

    return torch.bool


class PursuitEvasionEnv:
    """N parallel pursuit-evasion games; numpy arrays or torch tensors; games restart in the step they end."""

    def __init__(self, num_envs: int, config: GameConfig | None = None, seed: int | None = None, *,
                 backend: str = "numpy", device: Any = "cpu", condition: Condition | str = "training",
                 params: QuadrotorParams | None = None, dtype: str = "float32") -> None:
        """Build ``num_envs`` games; ``condition`` picks the spawn and whether parameters are randomized."""
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.config = config if config is not None else GameConfig()
        self.condition = Condition.parse(condition)
        self.params = params if params is not None else QuadrotorParams.crazyflie_brushless()
        self.randomize = self.condition is Condition.TRAINING and self.config.domain_randomization
        self._randomization = Randomization.paper() if self.randomize else None
        self._ops = get_ops(backend, device, dtype)
        self.backend = backend
        self.sim = QuadrotorSim(2 * self.num_envs, self.params, randomization=self._randomization,
                                seed=None if seed is None else seed + 1, backend=backend, device=device,
                                dtype=dtype, physics_hz=self.config.physics_hz,
                                policy_hz=self.config.policy_hz)
        self._rng = np.random.default_rng(seed)
        zeros = self._ops.zeros
        self._low = self._ops.asarray(np.asarray(self.config.arena_low))
        self._high = self._ops.asarray(np.asarray(self.config.arena_high))
        self._actions = zeros((2 * self.num_envs, ACTION_DIM))
        self._previous_rates = zeros((2 * self.num_envs, 3))
        self._previous_distance = zeros((self.num_envs,))
        self._obs = zeros((2 * self.num_envs, OBS_DIM))
        self._ones_obs = self._ops.asarray(np.ones(OBS_DIM))
        self._steps = _arrays.zeros_int(self._obs, self.num_envs)
        self._stats = EpisodeStatistics(self.num_envs, self._obs, self.config.dt)
        self._all_games = self._ops.index(np.arange(self.num_envs), self.num_envs)
        self._no_episode = self._stats.collect(self._all_games[:0], self._steps, self._previous_distance)
        self._needs_reset = True
        self._custom_parameters = False

    # ------------------------------------------------------------------ public API

    @property
    def observation_dim(self) -> int:
        """Length of one observation (24)."""
        return OBS_DIM

    @property
    def action_dim(self) -> int:
        """Length of one action (4)."""
        return ACTION_DIM

    @property
    def possible_agents(self) -> tuple[str, str]:
        """The role names, in the drone-row order of the simulator."""
        return _ROLE_NAMES

    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start every game; ``options`` may give ``"states"`` and ``"multipliers"`` per role."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"states", "multipliers"})
        if unknown:
            raise ValueError(f"reset: unknown options {unknown}; accepted: 'states', 'multipliers'")
        states = self._role_pair(options.get("states"), "states", QuadrotorState)
        multipliers = self._role_pair(options.get("multipliers"), "multipliers", ParameterMultipliers)
        obs_rows = self._start(self._all_games, states, multipliers)
        self._obs = obs_rows
        self._needs_reset = False
        return self._split(obs_rows), {}

    def step(self, actions: Mapping[str, Any]) -> StepResult:
        """Advance every game one policy step; return ``(obs, rewards, terminated, truncated, info)``."""
        if self._needs_reset:
            raise RuntimeError("PursuitEvasionEnv.step called before reset()")
        joint = self._check_actions(actions)
        self.sim.step(joint)
        return self._after_physics(joint)

    def close(self) -> None:
        """Release nothing (present for API symmetry with Gymnasium)."""

    # ------------------------------------------------------------------ step internals

    def _after_physics(self, joint: Any) -> StepResult:
        """Observations, rewards, outcomes, statistics and autoreset for the state after ``sim.step``."""
        n, config = self.num_envs, self.config
        state = self.sim.state
        xp = _arrays.namespace(state.pos)
        relative_position = state.pos[n:] - state.pos[:n]  # p_E - p_P
        relative_velocity = state.vel[n:] - state.vel[:n]
        obs = observe_arrays(state.pos, state.quat, state.vel, state.omega,
                             _arrays.concatenate([relative_position, -relative_position]),
                             _arrays.concatenate([relative_velocity, -relative_velocity]))
        distance = xp.sqrt((relative_position * relative_position).sum(1))
        captured = distance <= config.capture_radius
        v_close = closing_speed(relative_position, relative_velocity, distance)
        out_of_bounds = ~((state.pos >= self._low) & (state.pos <= self._high)).all(1)  # NaN counts as out
        rates = joint[:, :3]
        reg = regularizer(state.omega, rates, self._previous_rates, out_of_bounds, config)
        rewards = _arrays.concatenate([
            pursuer_reward(captured, capture_factor(v_close, config), self._previous_distance, distance,
                           reg[:n], config),
            evader_reward(captured, reg[n:], config)])
        speed = xp.sqrt((state.vel * state.vel).sum(1))
        body_rate = xp.sqrt((state.omega * state.omega).sum(1))
        self._steps += 1
        # Cheap screen (a matrix-vector product; numpy's row reduction is ~25x slower): a NaN or inf anywhere
        # in a row reaches that row's sum.
        broken = ~xp.isfinite(obs @ self._ones_obs)
        nan_reset = broken[:n] | broken[n:]
        if bool(nan_reset.any()):
            broken = ~xp.isfinite(obs).all(1)  # exact (a sum of huge finite values can overflow)
            nan_reset = broken[:n] | broken[n:]
            rewards, speed, body_rate = self._contain_non_finite(obs, broken, nan_reset, rewards, speed,
                                                                 body_rate)
        outcome = xp.where(captured, int(Outcome.CAPTURE),
                           xp.where(out_of_bounds[:n], int(Outcome.PURSUER_OOB),
                                    xp.where(out_of_bounds[n:], int(Outcome.EVADER_OOB),
                                             xp.where(self._steps >= config.horizon_steps,
                                                      int(Outcome.ESCAPE), int(Outcome.RUNNING)))))
        done = outcome != int(Outcome.RUNNING)
        self._stats.update(distance, speed, body_rate, rewards)
        self._previous_rates[:] = rates
        self._previous_distance = distance
        info: dict[str, Any] = {"outcome": outcome, "nan_reset": nan_reset}
        next_obs, episode = obs, self._no_episode
        if bool(done.any()):
            games = _arrays.nonzero(done)
            episode = self._stats.collect(games, outcome, xp.where(captured, v_close, float("nan")))
            next_obs = _arrays.copy(obs)
            next_obs[_arrays.concatenate([games, games + n])] = self._start(games, None, None)
        info["final_obs"] = self._split(obs)
        info["episode"] = episode
        self._obs = next_obs
        terminated = captured
        truncated = done & ~captured
        return self._split(next_obs), self._split(rewards), terminated, truncated, info

    def _contain_non_finite(self, obs: Any, broken: Any, nan_reset: Any, rewards: Any, speed: Any,
                            body_rate: Any) -> tuple[Any, Any, Any]:
        """Keep non-finite values inside: finite rewards and statistics, last finite obs in ``final_obs``."""
        xp = _arrays.namespace(obs)
        game_rows = _arrays.concatenate([nan_reset, nan_reset])
        obs[game_rows] = self._obs[game_rows]
        penalty = _arrays.as_float(broken, rewards) * -self.config.kappa_b
        rewards = xp.where(xp.isfinite(rewards), rewards, penalty)
        speed = xp.where(xp.isfinite(speed), speed, 0.0)
        body_rate = xp.where(xp.isfinite(body_rate), body_rate, 0.0)
        return rewards, speed, body_rate

    # ------------------------------------------------------------------ reset internals

    def _start(self, games: Any, states: dict[str, QuadrotorState] | None,
               multipliers: dict[str, ParameterMultipliers] | None) -> Any:
        """Put games ``games`` (K,) at their initial states; return their observations ``(2K, 24)``.

        Without given ``multipliers``, drones get fresh Table I multipliers under domain randomization
        and nominal parameters otherwise; spawned drones start with their rotors at their own hover speed.
        """
        n = self.num_envs
        count = int(games.shape[0])
        joint_multipliers = None
        if multipliers is not None:
            joint_multipliers = ParameterMultipliers.concatenate([multipliers[role] for role in _ROLE_NAMES])
            self._custom_parameters = not self.randomize
        elif self.randomize:
            joint_multipliers = self._randomization.sample(2 * count, self._rng)
        elif self._custom_parameters:  # drones given parameters by reset(options) go back to nominal
            joint_multipliers = ParameterMultipliers.ones(2 * count)
        if states is None:
            states = self._spawn(count, joint_multipliers)
        drones = _arrays.concatenate([games, games + n])
        joint = QuadrotorState.concatenate([self._to_backend(states[role]) for role in _ROLE_NAMES])
        mask = self._ops.zeros((2 * n,)) != 0
        mask[drones] = True
        self.sim.reset(mask, joint, joint_multipliers)
        started = self.sim.state[drones]
        relative_position = started.pos[count:] - started.pos[:count]
        relative_velocity = started.vel[count:] - started.vel[:count]
        xp = _arrays.namespace(started.pos)
        distance = xp.sqrt((relative_position * relative_position).sum(1))
        self._steps[games] = 0
        self._previous_distance[games] = distance
        self._previous_rates[drones] = 0.0
        self._stats.start(games, distance)
        return observe_arrays(started.pos, started.quat, started.vel, started.omega,
                              _arrays.concatenate([relative_position, -relative_position]),
                              _arrays.concatenate([relative_velocity, -relative_velocity]))

    def draw_start(self, count: int) -> tuple[dict[str, QuadrotorState], ParameterMultipliers | None]:
        """Draw what a reset of ``count`` games would from the env's generator: the joint Table I multipliers
        (pursuers then evaders; None without randomization), then the spawns with rotors at hover speed.
        ``reset(seed=s)`` of this env equals ``reset(options=...)`` with what ``draw_start`` returns right
        after seeding with ``s`` (the checkpoint scoring plays both conditions in one env this way)."""
        multipliers = self._randomization.sample(2 * count, self._rng) if self.randomize else None
        return self._spawn(count, multipliers), multipliers

    def _spawn(self, count: int, multipliers: ParameterMultipliers | None) -> dict[str, QuadrotorState]:
        """Spawns of ``count`` games from the env's generator, rotors at each drone's hover speed."""
        states = sample_spawn(count, self.config, self._rng, self.condition,
                              rotor_speed=self.params.hover_rotor_speed)
        if multipliers is not None:
            hover = self._hover_speed(multipliers)[:, None]
            states[_ROLE_NAMES[0]].rotor[:] = hover[:count]
            states[_ROLE_NAMES[1]].rotor[:] = hover[count:]
        return states

    def _hover_speed(self, multipliers: ParameterMultipliers) -> np.ndarray:
        """Per-drone hover rotor speed ``(K,)`` of randomized parameters (weight over 4 k_eta)."""
        speed = self.params.hover_rotor_speed * np.sqrt(multipliers.mass / multipliers.k_eta)
        return speed.astype(np.float32)

    def _to_backend(self, state: QuadrotorState) -> QuadrotorState:
        """Convert a state to the simulator's backend, dtype and device."""
        fields = {name: self._ops.asarray(getattr(state, name)) for name in QuadrotorState.FIELDS}
        return QuadrotorState(**fields)

    # ------------------------------------------------------------------ validation and layout

    def _split(self, stacked: Any) -> dict[str, Any]:
        """Split a ``(2N, ...)`` pursuers-then-evaders array into a dict keyed by role."""
        n = self.num_envs
        return {_ROLE_NAMES[0]: stacked[:n], _ROLE_NAMES[1]: stacked[n:]}

    def _check_actions(self, actions: Mapping[str, Any]) -> Any:
        """Validate both roles' actions and write them, clamped to [-1, 1], into the joint buffer."""
        if not isinstance(actions, Mapping):
            raise ValueError(f"step expects a dict {{'pursuer': (N, 4), 'evader': (N, 4)}}, got "
                             f"{type(actions).__name__}")
        given = {str(key) for key in actions}
        if given != set(_ROLE_NAMES):
            raise ValueError(f"step expects actions for exactly 'pursuer' and 'evader', got {sorted(given)}")
        n = self.num_envs
        for offset, role in ((0, _ROLE_NAMES[0]), (n, _ROLE_NAMES[1])):
            value = actions[role]
            shape = tuple(getattr(value, "shape", np.shape(value)))
            if shape != (n, ACTION_DIM):
                raise ValueError(f"actions['{role}'] must have shape ({n}, {ACTION_DIM}), got {shape}")
            _check_real_dtype(role, value)
            array = self._ops.asarray(value)
            if not _finite_sum(array) and not self._ops.all_finite(array):
                raise ValueError(f"actions['{role}'] (shape {shape}) contains NaN or inf")
            self._actions[offset:offset + n] = array
        self._ops.clip(self._actions, -1.0, 1.0, self._actions)
        return self._actions

    def _role_pair(self, value: Any, name: str, kind: type) -> dict[str, Any] | None:
        """Validate an ``options[name]`` dict of one ``kind`` per role with N rows each."""
        if value is None:
            return None
        if not isinstance(value, Mapping) or {str(key) for key in value} != set(_ROLE_NAMES):
            raise ValueError(f"reset: options['{name}'] must be a dict with keys 'pursuer' and 'evader'")
        pair = {str(key): item for key, item in value.items()}
        for role, item in pair.items():
            if not isinstance(item, kind):
                raise ValueError(f"reset: options['{name}']['{role}'] must be a {kind.__name__}, got "
                                 f"{type(item).__name__}")
            if item.num_drones != self.num_envs:
                raise ValueError(f"reset: options['{name}']['{role}'] has {item.num_drones} rows, expected "
                                 f"{self.num_envs} (one per game)")
            if kind is QuadrotorState and not all(self._ops.all_finite(self._ops.asarray(getattr(item, name)))
                                                  for name in QuadrotorState.FIELDS):
                raise ValueError(f"reset: options['{name}']['{role}'] contains NaN or inf")
        return pair

