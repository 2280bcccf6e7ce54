"""CasADi model-predictive pursuer and evader on a point-mass model (beyond the paper's baselines).

The model, a point mass integrated exactly over each policy step with the opponent predicted at constant
velocity, inside the arena through slacked L1-penalized bounds, is ``skyduel.oracles.mpc_problem``.

- pursuer: minimize the summed squared predicted distance (plus a small effort term);
- evader: minimize an APF-like potential of its predicted path, the pursuer repulsion ``1 / |gap|`` plus
  ``exp(-d / wall_decay)`` for each arena face, while staying inside. (Maximizing the squared distance, as
  at first, drives it into the arena corner farthest from the pursuer; once there every way out of the
  corner passes nearer the pursuer within the 0.4 s horizon, so the plan stays put until it is caught.)

The nonlinear program is built once (multiple shooting, ``expand=True``) as a CasADi ``Function`` and
batched over games with ``Function.map``; each slot keeps its last primal/dual solution, which warm-starts
the next solve shifted by one step. When a solve returns a non-finite or infeasible plan, the slot flies
its previous plan (shifted) instead. The first planned acceleration and the planned velocity one step
ahead are tracked by the cascaded velocity controller.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from skyduel.oracles.base import HandcraftedPolicy, ObservationView
from skyduel.oracles.mpc_problem import SOLVERS, MPCConfig, Problem, build_mpc_solver
from skyduel.policy import Role
from skyduel.slots import SlotState

__all__ = ["SOLVERS", "MPCConfig", "MPCPolicy", "build_mpc_solver"]


class MPCPolicy(HandcraftedPolicy, SlotState):
    """Batched CasADi MPC pursuer or evader with per-slot warm starts and a fallback plan."""

    def __init__(self, num_envs: int | None = None, config: Any | None = None, seed: int | None = None, *,
                 role: Role | str = Role.PURSUER, mpc: MPCConfig | None = None, **kwargs: Any) -> None:
        """MPC for ``role``; ``mpc`` holds the horizon, limits and solver."""
        super().__init__(num_envs, config, seed, **kwargs)
        self.role = Role(role)
        self.name = f"mpc_{self.role.value}"
        self.mpc = mpc or MPCConfig.for_role(self.role)
        self.problem = build_mpc_solver(self.role, self.mpc, self.arena, self.dt)
        self._mapped: dict[int, ca.Function] = {}
        self._fallback_mapped: dict[int, ca.Function] = {}
        self.fallback_solves = 0  # games the structured solver failed and IPOPT solved again
        self.solve_times: list[float] = []  # wall time per solved game of each batched call [s]
        # Per-slot warm start: the last plan, its multipliers, and whether the slot has one (new: cold).
        plan, constraints = (self.problem.plan_size,), (self.problem.num_constraints,)
        self._define_slots({"primal": (plan, np.float64), "dual_x": (plan, np.float64),
                            "dual_g": (constraints, np.float64), "warm": ((), bool)}, size=num_envs or 0)

    def _start_slots(self, rows: np.ndarray, rng: np.random.Generator | None) -> None:
        """New episodes start cold; their buffers stay until the first solve overwrites them."""
        self._warm[rows] = False

    def _reset(self, mask: np.ndarray | None, rng: np.random.Generator) -> None:
        """Reset slots start cold; ``None`` forgets every slot (``SlotState``)."""
        self._reset_slots(mask, rng)

    def _solver_for(self, count: int) -> ca.Function:
        """The solver mapped over ``count`` games (built once per batch size)."""
        if count not in self._mapped:
            self._mapped[count] = self.problem.solver.map(count, "serial")
        return self._mapped[count]

    def _fallback_for(self, count: int) -> ca.Function:
        """The fallback solver mapped over ``count`` games."""
        if count not in self._fallback_mapped:
            self._fallback_mapped[count] = self.problem.fallback.solver.map(count, "serial")
        return self._fallback_mapped[count]

    @staticmethod
    def _solve(problem: Problem, solver: Any, guess: np.ndarray, params: np.ndarray, lam_x: np.ndarray,
               lam_g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One batched solve from canonical guesses: canonical plans and bound multipliers, the solver's
        constraint multipliers, and which games solved (finite and feasible within 1e-3)."""
        count = guess.shape[0]
        result = solver(x0=problem.to_solver(guess).T, p=params.T, lbx=np.tile(problem.lbx, (count, 1)).T,
                        ubx=np.tile(problem.ubx, (count, 1)).T, lbg=np.tile(problem.lbg, (count, 1)).T,
                        ubg=np.tile(problem.ubg, (count, 1)).T,
                        lam_x0=problem.to_solver(lam_x, multipliers=True).T, lam_g0=lam_g.T)
        primal = problem.from_solver(np.asarray(result["x"]).T.reshape(count, -1))
        g = np.asarray(result["g"]).T.reshape(count, -1)
        violation = np.maximum(problem.lbg - g, 0.0) + np.maximum(g - problem.ubg, 0.0)
        ok = np.isfinite(primal).all(axis=1) & (np.nan_to_num(violation, nan=np.inf).max(axis=1) < 1e-3)
        dual_x = problem.from_solver(np.asarray(result["lam_x"]).T.reshape(count, -1))
        return primal, dual_x, np.asarray(result["lam_g"]).T.reshape(count, -1), ok

    def _initial_guess(self, rows: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Shifted previous solutions for warm slots, the start state held still for cold ones."""
        n = self.problem.horizon
        guess = self._primal[rows].copy()
        states = guess[:, : 6 * (n + 1)].reshape(-1, n + 1, 6)
        controls = guess[:, 6 * (n + 1): 6 * (n + 1) + 3 * n].reshape(-1, n, 3)
        states[:, :-1] = states[:, 1:].copy()
        controls[:, :-1] = controls[:, 1:].copy()
        cold = ~self._warm[rows]
        states[cold] = start[cold][:, None, :]
        controls[cold] = 0.0
        guess[:, : 6 * (n + 1)] = states.reshape(len(rows), -1)
        guess[:, 6 * (n + 1): 6 * (n + 1) + 3 * n] = controls.reshape(len(rows), -1)
        guess[:, 6 * (n + 1) + 3 * n:] = 0.0
        return guess

    def plan(self, view: ObservationView, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Solve the batched MPC; return the planned velocity one step ahead and the first acceleration."""
        problem = self.problem
        count = rows.size
        start = np.concatenate([view.position, view.velocity], axis=1).astype(np.float64)
        if self.mpc.clip_start_speed:
            start[:, 3:] = np.clip(start[:, 3:], -self.mpc.max_speed, self.mpc.max_speed)
        params = np.concatenate([start, view.opponent_position, view.opponent_velocity], axis=1)
        guess = self._initial_guess(rows, start)
        lam_x = np.where(self._warm[rows, None], self._dual_x[rows], 0.0)
        lam_g = np.where(self._warm[rows, None], self._dual_g[rows], 0.0)
        began = time.perf_counter()
        solver = self._solver_for(count)
        primal, dual_x, dual_g, ok = self._solve(problem, solver, guess, params, lam_x, lam_g)
        if problem.fallback is not None and not ok.all():
            # Guarded fallback: the games the structured solver failed are solved again by IPOPT from the
            # same guess (its multipliers have another layout: those slots restart their duals at zero).
            retry = np.flatnonzero(~ok)
            self.fallback_solves += retry.size
            fallback = problem.fallback
            again, again_x, _, again_ok = self._solve(
                fallback, self._fallback_for(retry.size), guess[retry], params[retry],
                np.zeros((retry.size, problem.plan_size)), np.zeros((retry.size, fallback.num_constraints)))
            solved = retry[again_ok]
            primal[solved], dual_x[solved], dual_g[solved] = again[again_ok], again_x[again_ok], 0.0
            ok[solved] = True
        self.solve_times.append((time.perf_counter() - began) / max(count, 1))
        # Failed solves keep the shifted previous plan (the warm-start guess) when there is one.
        fallback_plan = ~ok & self._warm[rows]
        primal[fallback_plan] = guess[fallback_plan]
        accepted = ok | fallback_plan
        self._primal[rows[accepted]] = primal[accepted]
        self._dual_x[rows[ok]] = dual_x[ok]
        self._dual_g[rows[ok]] = dual_g[ok]
        self._warm[rows] = accepted
        n = problem.horizon
        velocity_next = primal[:, 6 + 3: 6 + 6]
        accel_first = primal[:, 6 * (n + 1): 6 * (n + 1) + 3]
        # A cold slot whose first solve failed: hold position.
        velocity_next = np.where(accepted[:, None], velocity_next, 0.0)
        accel_first = np.where(accepted[:, None], accel_first, 0.0)
        return velocity_next.astype(np.float32), accel_first.astype(np.float32)

    def _act(self, view: ObservationView, index: np.ndarray | None) -> np.ndarray:
        """Plan, then track the plan's next velocity with its first acceleration as feed-forward."""
        rows = self._slot_rows(view.position.shape[0], index)
        velocity_ref, accel_ff = self.plan(view, rows)
        return self.controller.velocity_action(view.rotation, view.velocity, velocity_ref, accel_ff,
                                               index=index)
