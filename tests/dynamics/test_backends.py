"""numpy and torch run the same kernel: agreement, dtypes, devices, the ``backend`` helper."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from skyduel.dynamics import (
    QuadrotorParams,
    QuadrotorSim,
    QuadrotorState,
    Randomization,
    get_ops,
    namespace,
    step,
)


def _random_actions(steps: int, num: int, seed: int = 0) -> np.ndarray:
    """Smooth-ish random actions (steps, num, 4) that keep the drones flying."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-0.3, 0.3, (steps, num, 4)).astype(np.float32)
    return actions


def test_numpy_and_torch_agree_to_1e5_over_500_steps() -> None:
    num = 64
    actions = _random_actions(500, num)
    sims = [QuadrotorSim(num, randomization=Randomization.paper(), seed=7, backend=backend)
            for backend in ("numpy", "torch")]
    states = QuadrotorState.at_rest(np.random.default_rng(1).uniform(-1, 1, (num, 3)), 1500.0)
    for sim in sims:
        sim.reset(None, states, sims[0].multipliers)
    for k in range(500):
        sims[0].step(actions[k])
        sims[1].step(torch.from_numpy(actions[k]))
    a, b = sims[0].state, sims[1].state.to_numpy()
    assert isinstance(sims[1].state.pos, torch.Tensor)
    assert sims[1].state.pos.dtype == torch.float32
    # float32 rounding differs between numpy's and torch's kernels (libm, SIMD); the scaled difference
    # measured here stays below 1e-6 (about 8 float32 ulps) over the 500 steps and does not grow, so 1e-5
    # leaves a factor of ten for other CPUs and BLAS builds while a real kernel mismatch is orders larger.
    for name in QuadrotorState.FIELDS:
        reference = getattr(a, name)
        scale = max(1.0, float(np.abs(reference).max()))
        np.testing.assert_allclose(getattr(b, name), reference, atol=1e-5 * scale, err_msg=name)
    assert np.abs(a.pos - states.pos).max() > 0.1  # they really moved


def test_step_runs_on_torch_tensors_and_keeps_the_backend(params: QuadrotorParams) -> None:
    state = QuadrotorState.at_rest(np.zeros((3, 3)), params.hover_rotor_speed)
    torch_state = QuadrotorState(**{name: torch.from_numpy(getattr(state, name)) for name in state.FIELDS})
    command = np.full((3, 4), 1.1 * params.hover_rotor_speed, dtype=np.float32)
    out_np = step(state, params, command, 0.002)
    out_torch = step(torch_state, params, torch.from_numpy(command), 0.002)
    assert isinstance(out_torch.pos, torch.Tensor)
    np.testing.assert_allclose(out_torch.to_numpy().vel, out_np.vel, atol=1e-7)


def test_float64_on_request() -> None:
    sim = QuadrotorSim(4, dtype="float64")
    assert sim.state.pos.dtype == np.float64
    sim.step(np.zeros((4, 4)))
    assert sim.state.pos.dtype == np.float64
    torch_sim = QuadrotorSim(4, dtype="float64", backend="torch")
    assert torch_sim.state.pos.dtype == torch.float64


def test_namespace_and_get_ops_pick_backend_dtype_and_device() -> None:
    assert namespace(np.zeros(3, np.float32)).backend == "numpy"
    assert namespace(torch.zeros(3, dtype=torch.float64)).dtype_name == "float64"
    with pytest.raises(ValueError, match="backend"):
        get_ops("jax")
    with pytest.raises(ValueError, match="dtype"):
        get_ops("numpy", dtype="float16")
    with pytest.raises(ValueError, match="CPU only"):
        get_ops("numpy", device="cuda")


@pytest.mark.cuda
@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_cuda_matches_cpu() -> None:
    num = 256
    actions = _random_actions(100, num, seed=2)
    cpu = QuadrotorSim(num, randomization=Randomization.paper(), seed=3, backend="torch")
    gpu = QuadrotorSim(num, randomization=Randomization.paper(), seed=3, backend="torch", device="cuda")
    for k in range(100):
        cpu.step(torch.from_numpy(actions[k]))
        gpu.step(torch.from_numpy(actions[k]).cuda())
    assert gpu.state.pos.device.type == "cuda"
    np.testing.assert_allclose(gpu.state.to_numpy().pos, cpu.state.to_numpy().pos, atol=1e-4)
