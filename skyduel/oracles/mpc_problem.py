"""The point-mass MPC's nonlinear program (CasADi): its settings and the solver built once per role.

Model: a point mass with state ``x = (p, v)`` and the world acceleration ``u`` as input, integrated exactly
over each policy step (``p+ = p + v dt + u dt^2 / 2``, ``v+ = v + u dt``), ``horizon`` steps of the policy
period ahead. The opponent is predicted at constant velocity. The arena, shrunk by ``wall_margin``, bounds
every predicted position through one non-negative slack per step with an exact L1 penalty, so the problem
stays feasible when a drone starts near a wall. Speeds and accelerations are boxed to what the cascade and
the Crazyflie can do. The policy that solves it per game is ``skyduel.oracles.mpc.MPCPolicy``.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from skyduel.config import Checked, bounded, choice, non_negative, positive
from skyduel.dynamics.params import GRAVITY
from skyduel.oracles.base import Arena
from skyduel.policy import Role

__all__ = ["SOLVERS", "MPCConfig", "Problem", "build_mpc_solver"]

SOLVERS = ("fatrop", "ipopt", "sqpmethod")


@dataclasses.dataclass(frozen=True)
class MPCConfig(Checked):
    """Settings of the point-mass MPC."""

    horizon: int = bounded(20, 20)
    """Prediction steps of one policy period each (20 x 20 ms = 0.4 s)."""
    max_speed: float = positive(3.0)
    """Box on each planned velocity component [m/s] (the cascade's reference clamp)."""
    max_accel_xy: float = positive(8.0)
    """Box on the planned horizontal acceleration components [m/s^2] (about the 50 deg tilt limit)."""
    max_accel_up: float = positive(8.0)
    """Largest planned upward acceleration [m/s^2] (thrust-to-weight about 2)."""
    max_accel_down: float = positive(0.7 * GRAVITY)
    """Largest planned downward acceleration [m/s^2] (the cascade keeps 0.3 g of thrust)."""
    wall_margin: float = non_negative(0.3)
    """Clearance from the arena faces that the plan keeps [m]."""
    brake_accel: float = positive(4.0)
    """Deceleration assumed for the stopping point that must stay inside [m/s^2] (half the limit, for lag)."""
    effort_weight: float = non_negative(1e-3)
    """Weight of the summed squared acceleration [m^2 of distance cost per (m/s^2)^2]."""
    smoothness_weight: float = non_negative(0.0)
    """Weight of the squared change of acceleration between steps (keeps the evader's plan flyable)."""
    distance_weight: float = non_negative(1.0)
    """Weight of the signed summed squared predicted distance (pursuer: minimize, evader: maximize)."""
    repulsion_weight: float = non_negative(0.0)
    """Weight of the predicted inverse distance ``1 / |gap|`` (an evader's APF-like pursuer repulsion) [m]."""
    wall_weight: float = non_negative(0.0)
    """Weight of the wall potential ``exp(-d / wall_decay)`` summed over the six arena faces, d the distance
    of each predicted position to the face (keeps an evader off walls and out of corners)."""
    wall_decay: float = positive(0.3)
    """Decay length of the wall potential [m]."""
    slack_weight: float = positive(1e3)
    """Exact-penalty weight of the arena slack."""
    solver: str = choice("ipopt", *SOLVERS)
    """``ipopt``, ``fatrop`` (the same program in stage order, IPOPT again for the games it fails) or
    ``sqpmethod`` (with ``qrqp``), by measurement (benchmarks/oracles.py, closed loop, per game, 2 shared
    cores under heavy load): IPOPT warm-started 10 ms median, p95 16-25 ms for both roles; fatrop with
    ``clip_start_speed`` 0.32x IPOPT's median and 0.22x its p95 for the pursuer, about equal for the
    evader, but the MPC pursuer then captured far fewer APF evaders (2 of 16 evaluation games, seed 0,
    against IPOPT's 13 of 16; hover: 16 of 16 both), so IPOPT stays the default; sqpmethod 1.8 ms
    median for the pursuer but p95 0.3 s (stalls once the speed box and arena rows are active), and
    0.6 s median for the evader's concave cost."""
    max_iter: int = bounded(30, 1)
    """Iteration cap of one solve."""
    clip_start_speed: bool = False
    """Plan from the measured velocity clipped to ``max_speed``: the cascade overshoots the box by up to
    0.3 m/s, and from such a start no plan keeps the box after one step (the solve fails and the shifted
    plan is flown). Off by default: with it (and fatrop) the closed-loop results changed (see ``solver``)."""

    @classmethod
    def for_role(cls, role: Role | str) -> MPCConfig:
        """Defaults per role; the evader flies the repulsion and wall potential, with effort and smoothness.

        The squared-distance objective corners the evader: against pure pursuit at 1 m/s (evaluation
        spawn, seed 6) 7 of 16 evaders sat in a corner of the wall margin until captured. The potential
        keeps it off the walls, so it slips sideways past the pursuer instead: 16 of 16 escapes, closest
        approach >= 0.25 m. Without the effort and smoothness terms the plan chatters bang-bang between the
        acceleration bounds, which the drone cannot follow.
        """
        if Role(role) is Role.EVADER:
            return cls(effort_weight=0.02, smoothness_weight=0.02, distance_weight=0.0, repulsion_weight=3.0,
                       wall_weight=1.0)
        return cls()



@dataclasses.dataclass
class Problem:
    """The built NLP solver and the layout of its decision vector."""

    solver: ca.Function
    num_vars: int
    num_constraints: int
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    horizon: int
    solver_index: np.ndarray | None = None
    """Canonical index of each solver variable (the policy keeps plans as ``(X, U, S)``); None: identity."""
    canonical: np.ndarray | None = None
    """Solver position of each canonical variable."""
    copies: np.ndarray | None = None
    """Solver variables that repeat a canonical one (the previous acceleration state): no multiplier."""
    fallback: Problem | None = None
    """Problem solved for the games whose solve failed (IPOPT behind fatrop)."""

    @property
    def plan_size(self) -> int:
        """Width of a plan in the canonical layout ``(X (6, n+1), U (3, n), S (n))``."""
        return 6 * (self.horizon + 1) + 4 * self.horizon

    def to_solver(self, canonical: np.ndarray, multipliers: bool = False) -> np.ndarray:
        """Rows of canonical vectors in the solver's variable order."""
        if self.solver_index is None:
            return canonical
        values = canonical[:, self.solver_index]
        if multipliers:
            values[:, self.copies] = 0.0
        elif self.copies.any():
            values[:, np.flatnonzero(self.copies)[:3]] = 0.0  # the start's previous acceleration is 0
        return values

    def from_solver(self, values: np.ndarray) -> np.ndarray:
        """Rows of solver vectors in the canonical order."""
        return values if self.canonical is None else values[:, self.canonical]


def _potential(position: ca.SX, gap: ca.SX, config: MPCConfig, arena: Arena) -> ca.SX:
    """APF-like terms of one predicted step: pursuer repulsion ``1 / |gap|`` and the six wall potentials."""
    value = 0
    if config.repulsion_weight > 0:
        value += config.repulsion_weight / ca.sqrt(ca.sumsqr(gap) + 0.05**2)  # softened at 5 cm
    if config.wall_weight > 0:
        to_low = position - np.asarray(arena.low, dtype=float)
        to_high = np.asarray(arena.high, dtype=float) - position
        value += config.wall_weight * (ca.sum1(ca.exp(-to_low / config.wall_decay))
                                       + ca.sum1(ca.exp(-to_high / config.wall_decay)))
    return value


def build_mpc_solver(role: Role, config: MPCConfig, arena: Arena, dt: float) -> Problem:
    """Build the multiple-shooting NLP of ``role`` once; parameters are (own state, opponent p, v).

    ``fatrop`` gets the same program in stage order (``_build_staged``) with IPOPT behind it."""
    if config.solver == "fatrop":
        problem = _build_staged(role, config, arena, dt)
        problem.fallback = _build_canonical(role, dataclasses.replace(config, solver="ipopt"), arena, dt)
        return problem
    return _build_canonical(role, config, arena, dt)


def _bounds(config: MPCConfig) -> tuple[list[float], list[float], list[float], list[float]]:
    """Box bounds of one state (p, v) and one control (a, slack)."""
    state_low, state_high = [-np.inf] * 3 + [-config.max_speed] * 3, [np.inf] * 3 + [config.max_speed] * 3
    control_low = [-config.max_accel_xy, -config.max_accel_xy, -config.max_accel_down, 0.0]
    control_high = [config.max_accel_xy, config.max_accel_xy, config.max_accel_up, np.inf]
    return state_low, state_high, control_low, control_high


def _game_terms(role: Role, config: MPCConfig, arena: Arena) -> tuple[np.ndarray, np.ndarray, float, float]:
    """What both NLP layouts share: the arena box shrunk by the wall margin (low, high), the sign of the
    distance term (+1 pursuer, -1 evader) and the viability lookahead (braking time from full speed) [s]."""
    low = np.asarray(arena.low, dtype=float) + config.wall_margin
    high = np.asarray(arena.high, dtype=float) - config.wall_margin
    sign = 1.0 if Role(role) is Role.PURSUER else -1.0
    return low, high, sign, config.max_speed / (2.0 * config.brake_accel)


def _build_staged(role: Role, config: MPCConfig, arena: Arena, dt: float) -> Problem:
    """The same NLP in the stage form fatrop exploits: variables ``x0, u0, x1, u1, ..., xN``, each stage's
    constraints (gap closing, then the initial state, then the arena rows) depending on its own stage only.

    The arena rows of step k+1 are written through the (linear, exact) step from ``(x_k, u_k)``; with a
    smoothness term the state carries the previous acceleration, so no cost term spans two stages.
    Controls are ``(a, slack)``; solutions map to the canonical ``(X, U, S)`` layout of the policy.
    """
    n = config.horizon
    smooth = config.smoothness_weight > 0
    width = 9 if smooth else 6
    params = ca.SX.sym("p", 12)
    start, opponent_p, opponent_v = params[0:6], params[6:9], params[9:12]
    low, high, sign, lookahead = _game_terms(role, config, arena)
    states = [ca.SX.sym(f"x{k}", width) for k in range(n + 1)]
    controls = [ca.SX.sym(f"u{k}", 4) for k in range(n)]
    constraints, lbg, ubg, equality = [], [], [], []
    cost = 0

    def add(expression: ca.SX, lower: np.ndarray, upper: np.ndarray, equal: bool) -> None:
        constraints.append(expression)
        lbg.append(lower)
        ubg.append(upper)
        equality.extend([equal] * int(expression.shape[0]))

    for k in range(n):
        x, u = states[k], controls[k]
        p, v, a, slack = x[0:3], x[3:6], u[0:3], u[3]
        p_next, v_next = p + v * dt + 0.5 * dt**2 * a, v + dt * a
        following = ca.vertcat(p_next, v_next, a) if smooth else ca.vertcat(p_next, v_next)
        add(states[k + 1] - following, np.zeros(width), np.zeros(width), True)
        if k == 0:  # the start state (and no previous acceleration: the first step has no smoothness term)
            add(x - ca.vertcat(start, np.zeros(3)) if smooth else x - start, np.zeros(width), np.zeros(width),
                True)
        for point in (p_next, p_next + v_next * lookahead):
            add(point - slack, np.full(3, -np.inf), high, False)
            add(point + slack, low, np.full(3, np.inf), False)
        cost += config.effort_weight * ca.sumsqr(a) + config.slack_weight * slack
        if smooth and k > 0:
            cost += config.smoothness_weight * ca.sumsqr(a - x[6:9])
    for step in range(1, n + 1):
        position = states[step][0:3]
        gap = position - (opponent_p + step * dt * opponent_v)
        cost += sign * config.distance_weight * ca.sumsqr(gap) + _potential(position, gap, config, arena)
    variables = [item for k in range(n + 1) for item in ((states[k], controls[k]) if k < n else (states[k],))]
    options = {"expand": True, "print_time": False, "structure_detection": "auto", "equality": equality,
               "fatrop": {"print_level": 0, "max_iter": config.max_iter, "tol": 1e-4, "mu_init": 1e-2}}
    solver = ca.nlpsol(f"mpc_{Role(role).value}", "fatrop",
                       {"x": ca.vertcat(*variables), "p": params, "f": cost, "g": ca.vertcat(*constraints)},
                       options)
    state_low, state_high, control_low, control_high = _bounds(config)
    extra = [-np.inf] * 3 if smooth else []
    lbx, ubx, index, copies = [], [], [], []
    u_base, s_base = 6 * (n + 1), 6 * (n + 1) + 3 * n
    for k in range(n + 1):
        # The start state is fixed by its equality row: boxing it too makes a drone faster than
        # ``max_speed`` (the cascade overshoots it by a few cm/s) an infeasible problem.
        lbx += [-np.inf] * width if k == 0 else state_low + extra
        ubx += [np.inf] * width if k == 0 else state_high + [-value for value in extra]
        index += list(range(6 * k, 6 * k + 6))
        copies += [False] * 6
        if smooth:  # the previous acceleration: a copy of U[:, k-1] (of U[:, 0] at the start)
            index += list(range(u_base + 3 * max(k - 1, 0), u_base + 3 * max(k - 1, 0) + 3))
            copies += [True] * 3
        if k < n:
            lbx += control_low
            ubx += control_high
            index += [*range(u_base + 3 * k, u_base + 3 * k + 3), s_base + k]
            copies += [False] * 4
    solver_index, copy_mask = np.asarray(index), np.asarray(copies)
    canonical = np.empty(6 * (n + 1) + 4 * n, dtype=np.int64)
    canonical[solver_index[~copy_mask]] = np.flatnonzero(~copy_mask)
    g = ca.vertcat(*constraints)
    return Problem(solver, len(index), int(g.shape[0]), np.asarray(lbx), np.asarray(ubx),
                    np.concatenate(lbg), np.concatenate(ubg), n, solver_index, canonical, copy_mask)


def _build_canonical(role: Role, config: MPCConfig, arena: Arena, dt: float) -> Problem:
    """The NLP with variables ``(X, U, S)`` for IPOPT or sqpmethod."""
    n = config.horizon
    X = ca.SX.sym("x", 6, n + 1)
    U = ca.SX.sym("u", 3, n)
    S = ca.SX.sym("s", 1, n)
    P = ca.SX.sym("p", 12)
    start, opponent_p, opponent_v = P[0:6], P[6:9], P[9:12]
    low, high, sign, lookahead = _game_terms(role, config, arena)
    cost = 0
    constraints = [X[:, 0] - start]
    lbg, ubg = [np.zeros(6)], [np.zeros(6)]
    for k in range(n):
        p, v, u = X[0:3, k], X[3:6, k], U[:, k]
        constraints.append(X[:, k + 1] - ca.vertcat(p + v * dt + 0.5 * dt**2 * u, v + dt * u))
        lbg.append(np.zeros(6))
        ubg.append(np.zeros(6))
        predicted = opponent_p + (k + 1) * dt * opponent_v
        gap = X[0:3, k + 1] - predicted
        cost += sign * config.distance_weight * ca.sumsqr(gap) + config.effort_weight * ca.sumsqr(u)
        cost += config.slack_weight * S[0, k] + _potential(X[0:3, k + 1], gap, config, arena)
        if k > 0:
            cost += config.smoothness_weight * ca.sumsqr(u - U[:, k - 1])
        position, velocity = X[0:3, k + 1], X[3:6, k + 1]
        # Viability: the point ``lookahead`` seconds ahead at the planned velocity must be inside too, a
        # linear stand-in for the braking distance v^2 / (2 a) at the top speed (keeps the QP linear).
        stop = position + velocity * lookahead
        for point in (position, stop):
            constraints.append(point - S[0, k])  # <= high
            constraints.append(point + S[0, k])  # >= low
            lbg += [np.full(3, -np.inf), low]
            ubg += [high, np.full(3, np.inf)]
    w = ca.vertcat(ca.vec(X), ca.vec(U), ca.vec(S))
    g = ca.vertcat(*constraints)
    state_low, state_high, control_low, control_high = _bounds(config)
    x_bounds_low, x_bounds_high = np.tile(state_low, n + 1), np.tile(state_high, n + 1)
    u_low, u_high = np.tile(control_low[:3], n), np.tile(control_high[:3], n)  # the slack is bounded apart
    lbx = np.concatenate([x_bounds_low, u_low, np.zeros(n)])
    ubx = np.concatenate([x_bounds_high, u_high, np.full(n, np.inf)])
    nlp = {"x": w, "p": P, "f": cost, "g": g}
    method = config.solver
    if method == "ipopt":
        options = {"expand": True, "print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                   "ipopt.max_iter": config.max_iter, "ipopt.warm_start_init_point": "yes",
                   # A warm start sits near the solution: start with a small barrier parameter and push
                   # the warm iterate and multipliers only slightly off the bounds (2-3x faster here).
                   "ipopt.mu_init": 1e-4, "ipopt.warm_start_bound_push": 1e-6,
                   "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.tol": 1e-4}
    else:
        options = {"expand": True, "print_time": False, "print_header": False, "print_iteration": False,
                   "print_status": False, "max_iter": config.max_iter, "error_on_fail": False,
                   "qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False,
                                                       "print_info": False, "error_on_fail": False}}
    solver = ca.nlpsol(f"mpc_{Role(role).value}", method, nlp, options)
    return Problem(solver, int(w.shape[0]), int(g.shape[0]), lbx, ubx, np.concatenate(lbg),
                    np.concatenate(ubg), n)
