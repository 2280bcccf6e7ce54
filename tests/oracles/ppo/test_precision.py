"""skyduel.oracles.ppo.precision: the bfloat16 flag read from cpuinfo and what "auto" resolves to."""

from __future__ import annotations

import warnings

import pytest

from skyduel.oracles.ppo import PPO, PPOConfig, precision

_FLAGS = "processor\t: 0\nflags\t\t: fpu sse2 avx2 avx512f {extra}\nbogomips\t: 4000\n"


@pytest.mark.parametrize(("extra", "native"), [("avx512_bf16 avx512_vnni", True), ("amx_bf16", True),
                                               ("avx512_vnni", False)])
def test_the_cpu_flags_decide_native_bfloat16(tmp_path, extra, native):
    cpuinfo = tmp_path / f"cpuinfo-{native}-{len(extra)}"
    cpuinfo.write_text(_FLAGS.format(extra=extra), encoding="utf-8")
    assert precision.cpu_has_native_bfloat16(str(cpuinfo)) is native


def test_unreadable_cpuinfo_is_unknown(tmp_path):
    assert precision.cpu_has_native_bfloat16(str(tmp_path / "absent")) is None


@pytest.mark.parametrize("native", [True, False, None])
def test_auto_picks_bfloat16_only_where_it_is_native(monkeypatch, native):
    monkeypatch.setattr(precision, "cpu_has_native_bfloat16", lambda: native)
    expected = "bfloat16" if native else "float32"
    assert precision.resolve_update_precision("auto", "cpu") == expected
    assert precision.resolve_update_precision("float32", "cpu") == "float32"
    config = PPOConfig(actor_hidden=(8,), critic_hidden=(8,), num_envs=4, rollout_steps=2,
                       update_precision="auto")
    assert PPO(24, 4, config, seed=0).hidden_bfloat16 is bool(native)


def test_explicit_bfloat16_without_native_support_warns(monkeypatch):
    monkeypatch.setattr(precision, "cpu_has_native_bfloat16", lambda: False)
    with pytest.warns(RuntimeWarning, match="emulated and slower"):
        assert precision.resolve_update_precision("bfloat16", "cpu") == "bfloat16"
    monkeypatch.setattr(precision, "cpu_has_native_bfloat16", lambda: True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert precision.resolve_update_precision("bfloat16", "cpu") == "bfloat16"
