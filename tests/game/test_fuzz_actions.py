"""Fuzzed actions (NaN, inf, huge values, wrong shapes and dtypes) into ``PursuitEvasionEnv`` and
``OpponentMixtureEnv``: each step either raises the documented ``ValueError`` naming ``actions[...]`` or
steps with finite observations and rewards (out-of-range values are clamped to [-1, 1])."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from skyduel.game import OpponentMixtureEnv, PursuitEvasionEnv
from skyduel.oracles import make_policy

N = 3
SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

DTYPES = st.sampled_from([np.float32, np.float64, np.float16, np.int64, np.int8, np.uint8, np.bool_,
                          np.complex64, np.str_, np.object_])
SHAPES = st.sampled_from([(N, 4), (N, 4), (N, 4), (N,), (4,), (N, 3), (N, 5), (N + 1, 4), (1, 4), (N, 4, 1),
                          (0, 4), ()])


@st.composite
def action_arrays(draw: st.DrawFn) -> np.ndarray:
    """An array of a random dtype and shape; float entries include NaN, inf and huge values."""
    dtype, shape = draw(DTYPES), draw(SHAPES)
    if dtype is np.str_:
        return np.full(shape, draw(st.sampled_from(["0.5", "nan", "x", ""])), dtype=np.str_)
    if dtype is np.object_:
        array = np.empty(shape, dtype=object)
        array.fill(draw(st.sampled_from([None, 0.5, "a", (1, 2)])))
        return array
    if np.issubdtype(dtype, np.complexfloating):
        return np.full(shape, 0.5 + 1j, dtype=dtype)
    if np.issubdtype(dtype, np.floating):
        elements = st.floats(allow_nan=True, allow_infinity=True, width=16 if dtype is np.float16 else 32)
        return draw(hnp.arrays(dtype, shape, elements=elements))
    return draw(hnp.arrays(dtype, shape))


def _documented(error: Exception) -> bool:
    """The errors ``step`` documents: a ValueError naming the actions of a role."""
    return isinstance(error, ValueError) and "actions[" in str(error)


def _assert_contained(obs, rewards) -> None:
    for value in (obs, rewards):
        for array in (value.values() if isinstance(value, dict) else [value]):
            assert np.isfinite(np.asarray(array)).all()


ENV = PursuitEvasionEnv(N, seed=0)
ENV.reset(seed=0)


@SETTINGS
@given(pursuer=action_arrays(), evader=action_arrays())
def test_pursuit_evasion_env_refuses_or_contains_any_actions(pursuer, evader) -> None:
    try:
        obs, rewards, *_ = ENV.step({"pursuer": pursuer, "evader": evader})
    except Exception as error:
        assert _documented(error), repr(error)
        return
    _assert_contained(obs, rewards)


MIXTURE = OpponentMixtureEnv(PursuitEvasionEnv(N, seed=1), "pursuer",
                             [make_policy("hover", N, seed=0), make_policy("circle", N, seed=1)], [0.5, 0.5],
                             seed=1)
MIXTURE.reset(seed=1)


@SETTINGS
@given(actions=action_arrays())
def test_opponent_mixture_env_refuses_or_contains_any_actions(actions) -> None:
    try:
        obs, rewards, *_ = MIXTURE.step(actions)
    except Exception as error:
        assert _documented(error), repr(error)
        return
    _assert_contained(obs, rewards)
