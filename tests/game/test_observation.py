"""observe(): eq. (obs) against a direct float64 computation for tilted, yawed drones."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from skyduel.dynamics import QuadrotorState
from skyduel.game import OBS_SLICES, observe, quaternion_from_euler, rotation_matrix_flat


def _build_tilted_states(num: int, seed: int) -> tuple[QuadrotorState, QuadrotorState]:
    rng = np.random.default_rng(seed)

    def one() -> QuadrotorState:
        quat = quaternion_from_euler(rng.uniform(-0.6, 0.6, num), rng.uniform(-0.6, 0.6, num),
                                     rng.uniform(-np.pi, np.pi, num))
        return QuadrotorState(pos=rng.uniform(-2, 2, (num, 3)).astype(np.float32),
                              quat=quat.astype(np.float32),
                              vel=rng.normal(0, 2, (num, 3)).astype(np.float32),
                              omega=rng.normal(0, 3, (num, 3)).astype(np.float32),
                              rotor=np.full((num, 4), 1500.0, np.float32))

    return one(), one()


def _direct(own: QuadrotorState, opponent: QuadrotorState) -> np.ndarray:
    quat = own.quat.astype(np.float64)
    rotation = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix()  # scipy wants (x, y, z, w)
    rows = []
    for i in range(own.num_drones):
        R = rotation[i]
        dp = opponent.pos[i].astype(np.float64) - own.pos[i]
        dv = opponent.vel[i].astype(np.float64) - own.vel[i]
        rows.append(np.concatenate([R.reshape(-1), R.T @ own.vel[i], own.omega[i], own.pos[i], R.T @ dp,
                                    R.T @ dv]))
    return np.array(rows)


def test_observation_matches_direct_computation() -> None:
    own, opponent = _build_tilted_states(64, seed=3)
    obs = observe(own, opponent)
    assert obs.shape == (64, 24) and obs.dtype == np.float32
    np.testing.assert_allclose(obs, _direct(own, opponent), atol=2e-5, rtol=1e-5)


def test_observation_terms_have_the_documented_meaning() -> None:
    own, opponent = _build_tilted_states(16, seed=4)
    obs = observe(own, opponent).astype(np.float64)
    R = obs[:, OBS_SLICES["rotation"]].reshape(-1, 3, 3)
    # Rotating the body-frame relative position back with R gives the world-frame difference.
    world = np.einsum("nij,nj->ni", R, obs[:, OBS_SLICES["relative_position_body"]])
    np.testing.assert_allclose(world, opponent.pos - own.pos, atol=1e-5)
    np.testing.assert_allclose(obs[:, OBS_SLICES["position"]], own.pos)
    np.testing.assert_allclose(obs[:, OBS_SLICES["omega"]], own.omega)
    # A 90 degree yaw: body x is world y, so a world +y velocity is body +x.
    yawed = QuadrotorState.at_rest(np.zeros((1, 3)))
    yawed.quat[:] = quaternion_from_euler(np.zeros(1), np.zeros(1), np.full(1, np.pi / 2))
    yawed.vel[:] = [0.0, 1.0, 0.0]
    np.testing.assert_allclose(observe(yawed, yawed)[0, OBS_SLICES["velocity_body"]], [1, 0, 0], atol=1e-6)


def test_torch_matches_numpy() -> None:
    own, opponent = _build_tilted_states(32, seed=5)

    def as_torch(state: QuadrotorState) -> QuadrotorState:
        return QuadrotorState(**{name: torch.from_numpy(getattr(state, name)) for name in state.FIELDS})

    obs_torch = observe(as_torch(own), as_torch(opponent))
    assert isinstance(obs_torch, torch.Tensor)
    np.testing.assert_allclose(obs_torch.numpy(), observe(own, opponent), atol=1e-6)
    np.testing.assert_allclose(rotation_matrix_flat(torch.from_numpy(own.quat)).numpy(),
                               rotation_matrix_flat(own.quat), atol=1e-7)


def test_mismatched_batches_are_rejected() -> None:
    own, opponent = _build_tilted_states(4, seed=6)
    with pytest.raises(ValueError, match="4 drones"):
        observe(own, opponent[:3])
