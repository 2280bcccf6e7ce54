"""Property tests (hypothesis): no NaN, unit quaternions, clamping, and shape errors that name the shapes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from skyduel.dynamics import QuadrotorParams, QuadrotorSim, QuadrotorState, Randomization, step

PARAMS = QuadrotorParams.crazyflie_brushless()
finite = {"allow_nan": False, "allow_infinity": False}


@st.composite
def states(draw: st.DrawFn, num: int = 4) -> QuadrotorState:
    """Random but physical states: any attitude, fast motion and spin, rotor speeds in or out of range."""
    quat = draw(arrays(np.float64, (num, 4), elements=st.floats(-1, 1, **finite)))
    quat[np.linalg.norm(quat, axis=1) < 1e-3] = [1.0, 0.0, 0.0, 0.0]
    return QuadrotorState(
        pos=draw(arrays(np.float64, (num, 3), elements=st.floats(-10, 10, **finite))),
        quat=quat,
        vel=draw(arrays(np.float64, (num, 3), elements=st.floats(-20, 20, **finite))),
        omega=draw(arrays(np.float64, (num, 3), elements=st.floats(-30, 30, **finite))),
        rotor=draw(arrays(np.float64, (num, 4), elements=st.floats(-500, 3000, **finite))),
    )


@settings(max_examples=60, deadline=None)
@given(state=states(), command=arrays(np.float64, (4, 4), elements=st.floats(-1e4, 1e4, **finite)))
def test_step_never_makes_nan_keeps_unit_quaternions_and_clamps_rotors(state: QuadrotorState,
                                                                        command: np.ndarray) -> None:
    out = state
    for _ in range(5):
        out = step(out, PARAMS, command, 0.002)
    for name in QuadrotorState.FIELDS:
        assert np.isfinite(getattr(out, name)).all(), name
    np.testing.assert_allclose(np.linalg.norm(out.quat, axis=1), 1.0, atol=1e-12)
    assert (out.rotor >= 0).all()
    assert (out.rotor <= PARAMS.omega_max).all()


@settings(max_examples=30, deadline=None)
@given(actions=arrays(np.float32, (6, 4), elements=st.floats(-50, 50, width=32, **finite)),
       seed=st.integers(0, 2**16))
def test_sim_clamps_out_of_range_actions_and_stays_finite(actions: np.ndarray, seed: int) -> None:
    sims = [QuadrotorSim(6, randomization=Randomization.paper(), seed=seed) for _ in range(2)]
    for _ in range(3):
        sims[0].step(actions)
        sims[1].step(actions.clip(-1.0, 1.0))
    for name in QuadrotorState.FIELDS:
        a, b = getattr(sims[0].state, name), getattr(sims[1].state, name)
        assert np.isfinite(a).all()
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(np.linalg.norm(sims[0].state.quat, axis=1), 1.0, atol=1e-6)


@given(rows=st.integers(0, 6), cols=st.integers(0, 6))
def test_wrong_command_shapes_raise_value_errors_naming_the_shapes(rows: int, cols: int) -> None:
    state = QuadrotorState.at_rest(np.zeros((3, 3)))
    command = np.zeros((rows, cols))
    if (rows, cols) == (3, 4):
        step(state, PARAMS, command, 0.002)
        return
    with pytest.raises(ValueError, match=rf"\(3, 4\).*\({rows}, {cols}\)"):
        step(state, PARAMS, command, 0.002)
    sim = QuadrotorSim(3)
    with pytest.raises(ValueError, match=rf"\(3, 4\).*\({rows}, {cols}\)"):
        sim.step(command)


def test_state_fields_with_wrong_shapes_are_rejected() -> None:
    with pytest.raises(ValueError, match=r"quat must have shape \(N, 4\), got \(2, 3\)"):
        QuadrotorState(pos=np.zeros((2, 3)), quat=np.zeros((2, 3)), vel=np.zeros((2, 3)),
                       omega=np.zeros((2, 3)), rotor=np.zeros((2, 4)))
    with pytest.raises(ValueError, match="batch size"):
        QuadrotorState(pos=np.zeros((2, 3)), quat=np.zeros((3, 4)), vel=np.zeros((2, 3)),
                       omega=np.zeros((2, 3)), rotor=np.zeros((2, 4)))


def test_non_finite_actions_are_rejected() -> None:
    sim = QuadrotorSim(2)
    with pytest.raises(ValueError, match="NaN"):
        sim.step(np.array([[0.0, np.nan, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]))
