"""Oracles by name: the built-ins, a user's own, and the errors a wrong name or role gives."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from skyduel.errors import ConfigError, UnknownNameError
from skyduel.oracles import (
    OracleContext,
    StoredMember,
    make_oracle,
    make_policy,
    oracle_names,
    register_oracle,
)
from skyduel.oracles.stored import load_member_policy, save_member_policy
from skyduel.policy import Role


def test_builtin_oracles_are_registered() -> None:
    assert {"ppo", "imitation", "frozen"} <= set(oracle_names())


@pytest.mark.parametrize(("spec", "message"), [
    ("nope", "unknown oracle 'nope'; known oracles: .*frozen:<policy>.*imitation:<teacher>.*ppo"),
    ("imitation", "needs an argument: imitation:<teacher>"),
    ("ppo:frpn", "takes no argument"),
    ("frozen:no_such_policy", "unknown policy 'no_such_policy'"),
    ("imitation:no_such_teacher", "unknown policy 'no_such_teacher'"),
])
def test_bad_oracle_specs_name_the_problem(spec: str, message: str) -> None:
    with pytest.raises(UnknownNameError, match=message):
        make_oracle(spec)


def test_frozen_oracle_returns_its_policy_and_marks_the_folder(tmp_path: Path) -> None:
    oracle = make_oracle("frozen:apf")
    policy = oracle.best_response("evader", [make_policy("frpn")], np.array([1.0]),
                                  folder=tmp_path / "E-gen01")
    assert policy.name == "apf" and Role(policy.role) is Role.EVADER
    assert json.loads((tmp_path / "E-gen01" / "handcrafted.json").read_text()) == {"policy": "apf"}
    rebuilt = load_member_policy(tmp_path / "E-gen01", "evader", 4, 0)
    assert type(rebuilt) is type(policy)
    with pytest.raises(ConfigError, match="'apf' plays the evader, not the pursuer"):
        oracle.best_response("pursuer", [make_policy("hover")], np.array([1.0]))


class _Constant:
    """A tiny picklable policy (module level, so a stored member can be loaded again)."""

    def __init__(self, name: str, role: str, value: float) -> None:
        self.name, self.role, self.value = name, role, value

    def act(self, obs, index=None):
        return np.full((len(obs), 4), self.value, dtype=np.float32)

    def reset(self, mask=None, rng=None) -> None:
        pass


def test_a_user_oracle_registers_and_its_member_round_trips(tmp_path: Path) -> None:
    calls = []

    class ConstantOracle:
        def best_response(self, role, opponents, mixture, *, budget=None, warm_start=None, seed=0,
                          folder=None, generation=0):
            calls.append((role, [o.name for o in opponents], list(mixture), budget, warm_start))
            return _Constant(folder.name, role, 0.25)

    @register_oracle("constant-test", "returns a constant policy")
    def build(argument, context: OracleContext) -> ConstantOracle:
        return ConstantOracle()

    with pytest.raises(ValueError, match="already registered"):
        register_oracle("constant-test")(lambda argument, context: None)
    folder = tmp_path / "P-gen00"
    opponent = StoredMember("circle", Role.EVADER, "handcrafted")
    policy = make_oracle("constant-test").best_response("pursuer", [opponent], np.array([1.0]), budget=10,
                                                         folder=folder)
    save_member_policy(folder, policy)
    assert calls == [("pursuer", ["circle"], [1.0], 10, None)]
    stored = StoredMember("P-gen00", Role.PURSUER, "learned", folder)
    again = stored.policy(3, 0)
    assert again.name == "P-gen00" and again.value == 0.25
    np.testing.assert_array_equal(again.act(np.zeros((3, 24))), np.full((3, 4), 0.25, dtype=np.float32))


def test_an_unpicklable_result_is_refused_with_the_alternative(tmp_path: Path) -> None:
    class Local:  # defined in a function: pickle cannot find it again
        pass

    with pytest.raises(ConfigError, match=r"cannot be pickled.*policy\.pt or handcrafted\.json"):
        save_member_policy(tmp_path / "P-gen00", Local())
    assert not (tmp_path / "P-gen00" / "policy.pkl").exists()


def test_imitation_oracle_kickstarts_all_members_or_only_the_first(monkeypatch) -> None:
    """``kickstart_members``: ``all`` distils the teacher into every member, ``first`` only into the clone."""
    import dataclasses

    from skyduel.oracles.best_responses import ImitationThenPPO
    from skyduel.oracles.imitation_config import ImitationConfig

    calls = []
    monkeypatch.setattr(ImitationThenPPO, "_clone", lambda self, *args: {"clone": True})
    monkeypatch.setattr(ImitationThenPPO, "_train",
                        lambda self, role, opponents, mixture, budget, start, seed, folder, **options:
                        calls.append((start, options.get("kickstart") is not None)))
    import types

    previous = types.SimpleNamespace(name="P-gen00", checkpoint=Path("P-gen00/policy.pt"))  # a PPO member
    for members in ("all", "first"):
        imitation = dataclasses.replace(ImitationConfig(kickstart_steps=4), kickstart_members=members)
        oracle = make_oracle("imitation:frpn", OracleContext(imitation=imitation))
        oracle.best_response("pursuer", [make_policy("hover")], np.array([1.0]))
        oracle.best_response("pursuer", [make_policy("hover")], np.array([1.0]), warm_start=previous)
    clone, continued = {"clone": True}, Path("P-gen00/policy.pt")
    assert calls == [(clone, True), (continued, True), (clone, True), (continued, False)]
    with pytest.raises(ConfigError, match="not a PPO member"):  # a warm start without policy.pt
        make_oracle("imitation:frpn").best_response("pursuer", [make_policy("hover")], np.array([1.0]),
                                                    warm_start=StoredMember("x", Role.PURSUER, "learned"))
    with pytest.raises(ConfigError, match="kickstart_members"):
        ImitationConfig(kickstart_members="some")
