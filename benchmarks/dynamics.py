"""Drone-steps per second of the simulator: one drone advanced one 2 ms physics step, rate PID included.

Usage: OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 .venv/bin/python benchmarks/dynamics.py [--seconds S]
       [--sizes 1 64 1024 4096 16384] [--no-torch] [--no-crazyflow]

Prints, for each N: skyduel numpy (``QuadrotorSim``), a naive (N, 3) numpy implementation of the same
model with ``np.cross``/``einsum`` (the in-run baseline, so a ratio survives a loaded machine), skyduel
on torch CPU (one thread), and crazyflow 0.4.0 in body-rate mode when it is installed (the ``bench``
extra), with the ratios. Every figure is the best of a few repeats of ``--seconds`` each.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("SCIPY_ARRAY_API", "1")  # crazyflow refuses to load after scipy without it
import platform
import time
from collections.abc import Callable

import numpy as np

from skyduel.dynamics import GRAVITY, QuadrotorParams, QuadrotorSim, QuadrotorState

SUBSTEPS = 10  # physics steps per policy step (500 Hz / 50 Hz)


def _rate(run_policy_step: Callable[[], None], num: int, seconds: float, repeats: int = 3) -> float:
    """Best drone-steps per second of ``run_policy_step`` (which advances ``num`` drones 10 steps)."""
    run_policy_step()  # warm-up (allocation, JIT)
    best = 0.0
    for _ in range(repeats):
        calls, start = 0, time.perf_counter()
        while True:
            run_policy_step()
            calls += 1
            elapsed = time.perf_counter() - start
            if elapsed >= seconds:
                break
        best = max(best, calls * num * SUBSTEPS / elapsed)
    return best


def _hover_actions(num: int, params: QuadrotorParams) -> np.ndarray:
    """Small random rate actions around hover thrust."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (num, 4)).astype(np.float32)
    actions[:, 3] += 2.0 * params.mass * GRAVITY / params.thrust_max - 1.0
    return actions


def bench_skyduel(num: int, seconds: float, backend: str) -> float:
    """skyduel ``QuadrotorSim.step`` on ``backend`` (numpy or torch CPU)."""
    params = QuadrotorParams.crazyflie_brushless()
    sim = QuadrotorSim(num, params, backend=backend)
    sim.reset(None, QuadrotorState.at_rest(np.zeros((num, 3)), params.hover_rotor_speed))
    actions = sim.ops.asarray(_hover_actions(num, params))
    return _rate(lambda: sim.step(actions), num, seconds)


class NaiveSim:
    """The same model written the obvious way on (N, 3) arrays, as an in-run baseline."""

    def __init__(self, num: int, params: QuadrotorParams) -> None:
        """Drones at rest at hover rotor speed."""
        f32 = np.float32
        self.p = params
        self.dt = f32(0.002)
        self.pos = np.zeros((num, 3), f32)
        self.vel = np.zeros((num, 3), f32)
        self.quat = np.tile(np.array([1, 0, 0, 0], f32), (num, 1))
        self.omega = np.zeros((num, 3), f32)
        self.rotor = np.full((num, 4), params.hover_rotor_speed, f32)
        self.integral = np.zeros((num, 3), f32)
        self.prev = np.zeros((num, 3), f32)
        self.J = np.array(params.inertia, f32)
        gains = (params.rate_kp, params.rate_ki, params.rate_kd)
        self.kp, self.ki, self.kd = (np.array(gain, f32) for gain in gains)
        wrench = np.vstack([np.ones(4), params.allocation])
        self.alloc = params.allocation.astype(f32)
        self.inv_wrench = np.linalg.inv(wrench).astype(f32)
        self.alpha = f32(np.exp(-0.002 / params.tau_mot))
        self.K = np.array([params.k_aero_xy, params.k_aero_xy, params.k_aero_z], f32)

    def _rotation(self) -> np.ndarray:
        """(N, 3, 3) body-to-world rotation matrices."""
        w, x, y, z = self.quat.T
        rows = [np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)]
        return np.stack(rows, -2)

    def substep(self, omega_cmd: np.ndarray, thrust: np.ndarray) -> None:
        """Rate PID, allocation, motor update and semi-implicit Euler of eq. (1)."""
        p, dt = self.p, self.dt
        err = omega_cmd - self.omega
        self.integral = np.clip(self.integral + err * dt, -1.0, 1.0)
        alpha = self.kp * err + self.ki * self.integral - self.kd * (self.omega - self.prev) / dt
        self.prev = self.omega.copy()
        torque = self.J * alpha + np.cross(self.omega, self.J * self.omega)
        wrench = np.concatenate([thrust[:, None], torque], axis=1)
        forces = np.clip(np.einsum("ij,nj->ni", self.inv_wrench, wrench), 0.0, p.k_eta * p.omega_max**2)
        command = np.sqrt(forces / p.k_eta)
        self.rotor = np.clip(self.alpha * self.rotor + (1 - self.alpha) * command, 0.0, p.omega_max)
        thrusts = p.k_eta * self.rotor**2
        rot = self._rotation()
        v_body = np.einsum("nji,nj->ni", rot, self.vel)
        f_body = -self.rotor.sum(1, keepdims=True) * self.K * v_body
        f_body[:, 2] += thrusts.sum(1)
        acc = np.einsum("nij,nj->ni", rot, f_body) / p.mass
        acc[:, 2] -= GRAVITY
        tau = np.einsum("ij,nj->ni", self.alloc, thrusts)
        self.omega = self.omega + dt * (tau - np.cross(self.omega, self.J * self.omega)) / self.J
        self.vel = self.vel + dt * acc
        self.pos = self.pos + dt * self.vel
        w, v = self.quat[:, :1], self.quat[:, 1:]
        dq = np.concatenate([-(v * self.omega).sum(1, keepdims=True),
                             w * self.omega + np.cross(v, self.omega)], 1)
        quat = self.quat + 0.5 * dt * dq
        self.quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)


def bench_naive(num: int, seconds: float) -> float:
    """The naive (N, 3) numpy baseline."""
    params = QuadrotorParams.crazyflie_brushless()
    sim = NaiveSim(num, params)
    actions = _hover_actions(num, params)
    omega_cmd = actions[:, :3] * np.array([params.omega_max_xy] * 2 + [params.omega_max_z], np.float32)
    thrust = (actions[:, 3] + 1) * np.float32(0.5 * params.thrust_max)

    def policy_step() -> None:
        for _ in range(SUBSTEPS):
            sim.substep(omega_cmd, thrust)

    return _rate(policy_step, num, seconds)


def _make_crazyflow_step(num: int) -> Callable[[], None]:
    """Build crazyflow 0.4.0's body-rate simulator for ``num`` drones; return a 10-step policy call.

    First-principles dynamics (the only kind crazyflow allows in body-rate mode), one drone per world,
    500 Hz physics and body-rate control, JAX on the CPU; the call blocks until JAX has finished.
    """
    import jax
    from crazyflow import Control, Dynamics, Sim

    sim = Sim(n_worlds=num, n_drones=1, dynamics=Dynamics.first_principles, control=Control.body_rate,
              freq=500, body_rate_freq=500, device="cpu")
    sim.reset()
    command = np.zeros((num, 1, 4), dtype=np.float32)
    command[..., 3] = float(sim.data.params.mass.mean()) * GRAVITY  # hover collective thrust [N]

    def policy_step() -> None:
        sim.body_rate_control(command)
        sim.step(SUBSTEPS)
        jax.block_until_ready(sim.data.states.pos)

    return policy_step


def bench_crazyflow(num: int, seconds: float) -> float | str:
    """crazyflow 0.4.0 (JAX CPU) in body-rate mode, 10 physics steps per call; or why it is unavailable."""
    try:
        policy_step = _make_crazyflow_step(num)
    except ImportError as error:
        return f"unavailable: {error}"
    except Exception as error:  # report whatever crazyflow raises
        return f"failed: {type(error).__name__}: {error}"
    return _rate(policy_step, num, seconds)


def _si(rate: float) -> str:
    """Format a rate as 12.3M / 456.7k."""
    return f"{rate / 1e6:.2f}M" if rate >= 1e6 else f"{rate / 1e3:.1f}k"


def main() -> None:
    """Run the benchmark and print one table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="length of each timed repeat")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096, 16384])
    parser.add_argument("--no-torch", action="store_true")
    parser.add_argument("--no-crazyflow", action="store_true")
    parser.add_argument("--crazyflow-threads", type=int, default=1,
                        help="XLA CPU threads for crazyflow (1: the same single core as numpy)")
    args = parser.parse_args()
    if args.crazyflow_threads == 1:  # must be set before jax is imported
        single_thread = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
        os.environ.setdefault("XLA_FLAGS", single_thread)
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        args.no_torch = True
    print(f"machine: {platform.processor() or platform.machine()}, os.cpu_count()={os.cpu_count()}, "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, numpy {np.__version__}")
    print("drone-steps/s (one drone, one 2 ms physics step with rate PID and allocation); best of 3 repeats")
    print(f"{'N':>6} {'skyduel numpy':>14} {'naive numpy':>12} {'ratio':>6} {'torch CPU':>11} "
          f"{'crazyflow':>11} {'numpy/cf':>8}")
    for num in args.sizes:
        fast = bench_skyduel(num, args.seconds, "numpy")
        naive = bench_naive(num, args.seconds)
        torch_rate = "-" if args.no_torch else _si(bench_skyduel(num, args.seconds, "torch"))
        crazy = "-" if args.no_crazyflow else bench_crazyflow(num, args.seconds)
        if isinstance(crazy, float):
            crazy_text, ratio = _si(crazy), f"{fast / crazy:.2f}"
        else:
            crazy_text, ratio = crazy, "-"
        print(f"{num:>6} {_si(fast):>14} {_si(naive):>12} {fast / naive:6.1f} {torch_rate:>11} "
              f"{crazy_text:>11} {ratio:>8}", flush=True)

if __name__ == "__main__":
    main()
