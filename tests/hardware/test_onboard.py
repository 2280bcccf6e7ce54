"""The onboard path: the app-channel packet, ``skyduel fly --onboard --sim`` with the compiled C policies in
the simulated firmware, the lost app-channel stream ending in the documented safe state (hover, then land),
and the firmware app's layout and sources (type-checked against declaration stubs, footprint on a
Cortex-M4F where ``arm-none-eabi-gcc`` is installed)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skyduel.cli import main
from skyduel.game import GameConfig
from skyduel.hardware.crtp import APP_CHANNEL, PLATFORM, PacketError, decode_packet, encode_opponent_state
from skyduel.hardware.firmware_app import STUBS, export_firmware_app
from skyduel.hardware.link import FlightPhase
from skyduel.hardware.session import simulated_session
from skyduel.hardware.sim_onboard import AppPhase
from skyduel.oracles.ppo.c_export import export_c
from skyduel.oracles.ppo.c_footprint import (
    CORTEX_M4_FLAGS,
    STM32F405_FLASH,
    STM32F405_RAM,
    cortex_m4_footprint,
)
from skyduel.oracles.ppo.c_policy import c_compiler, load_c_policy
from tests.hardware.conftest import FAST_TRIAL
from tests.oracles.ppo.c_export_fixtures import controller_policy, handcrafted, random_policy, record_games

TRAINED_PURSUER = Path(__file__).parent / "data" / "quick_pursuer.pt"
needs_gcc = pytest.mark.skipif(c_compiler() is None, reason="no C compiler (gcc or $CC) installed")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Exported C folders of a flying pursuer and evader (affine controllers in an ELU MLP)."""
    recording = record_games(*handcrafted(8, seed=3), games=8, steps=100, seed=3)
    folders = {}
    for role, seed in (("pursuer", 11), ("evader", 12)):
        folders[role] = tmp_path_factory.mktemp(f"onboard-{role}")
        export_c(controller_policy(role, seed, recording.obs[role].astype(np.float64)), folders[role])
    return folders


def test_opponent_state_packet_fits_the_app_channel_and_round_trips() -> None:
    """26 bytes (APPCHANNEL_MTU is 30); decoding gives back the state and the flag; junk is refused."""
    data = encode_opponent_state((1.0, -2.0, 0.5), (0.1, 0.2, -0.3), True, 300)
    assert len(data) == 26
    command = decode_packet(PLATFORM, APP_CHANNEL, data)
    assert command.method == "send_opponent_state"
    assert np.allclose(command.args[0], (1.0, -2.0, 0.5)) and np.allclose(command.args[1], (0.1, 0.2, -0.3))
    assert command.args[2:] == (True, 300 % 256)
    with pytest.raises(PacketError, match="bytes"):
        decode_packet(PLATFORM, APP_CHANNEL, data[:-1])
    with pytest.raises(PacketError, match="flags"):
        decode_packet(PLATFORM, APP_CHANNEL, data[:24] + b"\x04\x00")


@needs_gcc
def test_fly_onboard_sim_completes_with_its_log(exported, tmp_path, capsys, monkeypatch) -> None:
    """The CLI flies one simulated onboard trial: the apps fly the C policies, the log and summary exist.

    The pursuer is the trained quick-run checkpoint (exported by the CLI), the evader an exported folder. To
    keep the default suite short the game lasts 4 s and the high-level phases are the fast ones.
    """
    import skyduel.game
    import skyduel.hardware.runner

    monkeypatch.setattr(skyduel.game, "GameConfig", lambda: GameConfig(horizon_s=4.0))
    monkeypatch.setattr(skyduel.hardware.runner, "TrialConfig", lambda: FAST_TRIAL)
    out = tmp_path / "fly"
    code = main(["fly", "--pursuer", str(TRAINED_PURSUER), "--evader", str(exported["evader"]),
                 "--onboard", "--sim", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    assert "onboard C policy" in text and "engage flag cleared" in text
    log = pd.read_parquet(out / "trial_000.parquet")
    summary = pd.read_csv(out / "summary.csv")
    assert summary["aborted"].sum() == 0 and summary["refused"].sum() == 0
    assert (log["phase"] == "engage").sum() > 20  # the apps flew the engagement
    assert (out / "onboard" / "pursuer" / "skyduel_policy.c").is_file()


@needs_gcc
def test_lost_app_channel_stream_hovers_then_lands(exported) -> None:
    """The evader's radio goes silent mid-engagement: its app holds within 0.1 s of staleness, then lands."""
    policies = {role: load_c_policy(folder, role) for role, folder in exported.items()}
    session = simulated_session(GameConfig(horizon_s=3.0), seed=2, trial=FAST_TRIAL, onboard=policies)
    engage_start = FAST_TRIAL.takeoff_duration + FAST_TRIAL.goto_duration + FAST_TRIAL.settle_duration
    session.fleet.cut_link("cf2", engage_start + 1.0)
    session.runner.run_trial(policies["pursuer"], policies["evader"], 0, np.random.default_rng(0))
    session.clock.sleep_until(session.clock.now() + 1.0)  # the evader is on its own now
    firmware, app = session.fleet.firmware[1], session.fleet.apps[1]
    messages = [message for _, message in firmware.log]
    stale = next(time for time, message in firmware.log if "opponent data stale" in message)
    assert stale - session.fleet.firmware[1].link_cut_at <= 0.1 + 0.03  # stale_after + a period + latency
    assert messages.index(next(m for m in messages if "stale" in m)) < messages.index("hold over: landing")
    assert app.phase is AppPhase.LANDING and firmware.phase is FlightPhase.IDLE and not firmware.crashed
    assert float(session.fleet.true_state().pos[1, 2]) < 0.02
    assert session.fleet.firmware[0].phase in (FlightPhase.IDLE, FlightPhase.LOCKED)  # the ground landed it


@needs_gcc
def test_firmware_app_layout_and_sources_type_check(exported, tmp_path) -> None:
    """The out-of-tree layout is complete and the app compiles (-Werror) against the declaration stubs."""
    app = tmp_path / "app"
    export_firmware_app(random_policy("evader", 3, np.zeros((4, 24))), app)
    for name in ("Makefile", "Kbuild", "app-config", "src/Kbuild", "src/skyduel_app.c",
                 "src/skyduel_policy.c", "src/skyduel_observation.c", "src/skyduel_app_config.h"):
        assert (app / name).is_file(), name
    assert "tools/make/oot.mk" in (app / "Makefile").read_text()
    assert "CONFIG_APP_ENABLE=y" in (app / "app-config").read_text()
    command = [c_compiler(), "-std=gnu11", "-Wall", "-Wextra", "-Werror", "-O2", "-I", str(STUBS), "-I",
               str(app / "src"), "-c", str(app / "src" / "skyduel_app.c"), "-o", str(tmp_path / "app.o")]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None,
                    reason="arm-none-eabi-gcc not installed (apt-get install gcc-arm-none-eabi)")
def test_cortex_m4f_footprint_fits_the_stm32f405(exported, tmp_path) -> None:
    """The policy (and the app, against the stubs) cross-compiles for the Cortex-M4F; flash, RAM and cycles
    per step fit the vehicle."""
    footprint = cortex_m4_footprint(exported["pursuer"])
    print(f"flash {footprint['flash_bytes']} B / {STM32F405_FLASH}, RAM {footprint['ram_bytes']} B / "
          f"{STM32F405_RAM}, >= {footprint['cycles_per_step']} cycles = "
          f"{footprint['milliseconds_per_step']:.2f} ms per step")
    assert footprint["flash_bytes"] < 0.25 * STM32F405_FLASH  # room for the firmware (a few hundred KB)
    linked = footprint["linked_flash_bytes"]  # None where newlib is missing
    assert linked is None or abs(linked - footprint["flash_bytes"]) < 4096  # libm adds ~0.6 KB (expm1f)
    assert footprint["ram_bytes"] < 0.05 * STM32F405_RAM
    assert "vmul.f32" in footprint["inner_loop"]
    assert footprint["milliseconds_per_step"] < 20.0 / 4  # well inside the 50 Hz period
    app = tmp_path / "app"
    export_firmware_app(random_policy("pursuer", 4, np.zeros((4, 24))), app)
    command = ["arm-none-eabi-gcc", *CORTEX_M4_FLAGS, "-std=gnu11", "-I", str(STUBS), "-I", str(app / "src"),
               "-c", str(app / "src" / "skyduel_app.c"), "-o", str(tmp_path / "app.o")]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr


def test_cflib_link_sends_the_opponent_state_on_the_app_channel() -> None:
    """Through a real cflib ``Crazyflie``, ``send_opponent_state`` is one port-13 channel-2 packet that the
    simulated firmware decodes back to the state (the port and channel are cflib's, not ours)."""
    from tests.hardware.test_cflib_packets import _build_link

    link, driver = _build_link(12)
    link.send_opponent_state((0.5, 1.0, 1.5), (-0.2, 0.0, 0.3), True, 7)
    ((port, channel, data),) = driver.sent
    assert (port, channel) == (PLATFORM, APP_CHANNEL)
    command = decode_packet(port, channel, data)
    assert np.allclose(command.args[0], (0.5, 1.0, 1.5)) and command.args[2:] == (True, 7)


def test_fly_onboard_refuses_a_handcrafted_policy(tmp_path, capsys) -> None:
    """Onboard flight needs a C export: a registered name is a one-line error (exit 2)."""
    code = main(["fly", "--pursuer", "frpn", "--evader", "hover", "--onboard", "--sim", "--out",
                 str(tmp_path)])
    assert code == 2
    assert "onboard flight runs an exported C policy" in capsys.readouterr().err
