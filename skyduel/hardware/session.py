"""Wiring: policies by name or path, and the runner over simulated or real Crazyflies."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from skyduel.config import Checked, bounded, non_negative, positive
from skyduel.errors import ConfigError
from skyduel.game import GameConfig
from skyduel.hardware.clock import RealClock, SimulatedClock
from skyduel.hardware.mocap import MotionCaptureSource, SimulatedPoseSource
from skyduel.hardware.runner import TrialConfig, TrialRunner
from skyduel.hardware.safety import SafetyConfig
from skyduel.hardware.sim_link import FirmwareConfig, SimulatedFleet
from skyduel.policy import Policy, Role

__all__ = ["MocapNoise", "Session", "hardware_session", "resolve_c_policy", "resolve_policy",
           "simulated_session"]


def resolve_policy(spec: str, role: Role | str, game: GameConfig | None = None,
                   seed: int | None = None) -> Policy:
    """A registered handcrafted policy by name, a learned one from a ``policy.pt`` path (or its folder), or a
    run's deployable agent folder (``RUN/agents/<role>``: its Nash mixture, one member drawn per trial)."""
    from skyduel.oracles.mixture_policy import is_agent_folder, load_agent_policy

    role = Role(role)
    if is_agent_folder(spec):
        policy = load_agent_policy(spec, 1, game or GameConfig(), seed)
        if Role(policy.role) is not role:
            raise ConfigError(f"{spec} plays the {Role(policy.role).value}, not the {role.value}")
        return policy
    if Path(spec).exists():
        import torch

        from skyduel.oracles.ppo import load_policy

        torch.set_num_threads(1)
        return load_policy(spec, role)
    from skyduel.oracles import make_policy

    policy = make_policy(spec, num_envs=1, config=game or GameConfig(), seed=seed)
    if Role(policy.role) is not role:
        raise ConfigError(f"policy {spec!r} plays the {Role(policy.role).value}, not the {role.value}")
    return policy


def resolve_c_policy(spec: str, role: Role | str, build: Path) -> Any:
    """The C policy of an exported directory, or of a ``policy.pt`` exported to ``build`` first (onboard)."""
    from skyduel.oracles.ppo.c_export import MANIFEST, export_c
    from skyduel.oracles.ppo.c_policy import load_c_policy

    path = Path(spec)
    if path.is_dir() and ((path / MANIFEST).is_file() or (path / "src" / MANIFEST).is_file()):
        return load_c_policy(path, role)
    if not path.exists():
        raise ConfigError(f"onboard flight runs an exported C policy: {spec!r} is neither a policy.pt nor a "
                          "directory written by `skyduel export --c`")
    policy = resolve_policy(spec, role)
    export_c(policy, build)
    return load_c_policy(build, role)


@dataclasses.dataclass(frozen=True)
class MocapNoise(Checked):
    """Simulated motion capture (defaults: a good Vicon/OptiTrack set-up at the paper's 100 Hz)."""

    config_label: ClassVar[str] = "MocapNoise."

    rate_hz: float = positive(100.0)
    position_noise: float = non_negative(1e-3)
    attitude_noise_deg: float = non_negative(0.5)
    latency: float = non_negative(0.005)
    jitter: float = non_negative(0.002)
    drop_probability: float = bounded(0.02, 0, 1, high_open=True)



@dataclasses.dataclass
class Session:
    """A runner and what it flies with (the fleet is None on real hardware)."""

    runner: TrialRunner
    clock: Any
    poses: Any
    fleet: SimulatedFleet | None = None
    links: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def close(self) -> None:
        """Stop motion capture and close the links (links refuse while flying)."""
        self.poses.stop()
        for link in self.links.values():
            link.close()


def simulated_session(game: GameConfig | None = None, *, seed: int = 0,
                      firmware: FirmwareConfig | None = None, mocap: MocapNoise | None = None,
                      trial: TrialConfig | None = None, safety: SafetyConfig | None = None,
                      onboard: Mapping[str, Any] | None = None) -> Session:
    """Two simulated Crazyflies ("cf1" pursuer, "cf2" evader) on the floor below the evaluation spawns.

    ``onboard`` maps each role to its ``CPolicy``: the drones then run the simulated onboard app.
    """
    game = game or GameConfig()
    mocap = mocap or MocapNoise()
    clock = SimulatedClock()
    spawn = game.evaluation_spawn
    floor = np.array([[*spawn.pursuer_position[:2], 0.0], [*spawn.evader_position[:2], 0.0]])
    fleet = SimulatedFleet(clock, ["cf1", "cf2"], floor, firmware=firmware, seed=seed,
                           physics_hz=game.physics_hz)
    poses = SimulatedPoseSource(["cf1", "cf2"], fleet.true_pose_at, clock, rate_hz=mocap.rate_hz,
                                position_noise=mocap.position_noise,
                                attitude_noise=np.radians(mocap.attitude_noise_deg), latency=mocap.latency,
                                jitter=mocap.jitter, drop_probability=mocap.drop_probability, seed=seed + 1)
    poses.start()
    links = {"pursuer": fleet.link("cf1"), "evader": fleet.link("cf2")}
    for link in links.values():
        link.connect()
    runner = TrialRunner(links, poses, clock, game=game, config=trial, safety=safety,
                         onboard=onboard is not None)
    if onboard is not None:
        from skyduel.hardware.sim_onboard import SimulatedOnboardApp

        for role, name in (("pursuer", "cf1"), ("evader", "cf2")):
            fleet.install_app(name, SimulatedOnboardApp(onboard[role], safety=runner.safety.config))
    return Session(runner, clock, poses, fleet, links)


def hardware_session(uri_pursuer: str, uri_evader: str, mocap_type: str, mocap_host: str, *,
                     bodies: Mapping[str, str] | None = None, platform: str = "cf21bl",
                     game: GameConfig | None = None, trial: TrialConfig | None = None,
                     safety: SafetyConfig | None = None, onboard: bool = False) -> Session:
    """Two real Crazyflies over cflib and a motion-capture system through ``motioncapture``.

    ``onboard``: the drones run the skyduel firmware app; the runner sends opponent states, no setpoints.
    """
    from skyduel.hardware.cflib_link import CflibLink

    bodies = dict(bodies or {"pursuer": "cf1", "evader": "cf2"})
    clock = RealClock()
    options = {"hostname": mocap_host} if mocap_type != "mock" else {"rigid_bodies": mocap_host}
    poses = MotionCaptureSource(mocap_type, options, [bodies["pursuer"], bodies["evader"]], clock)
    links = {"pursuer": CflibLink(uri_pursuer, bodies["pursuer"], platform),
             "evader": CflibLink(uri_evader, bodies["evader"], platform)}
    for link in links.values():
        link.connect()
    poses.start()
    runner = TrialRunner(links, poses, clock, bodies=bodies, game=game, config=trial, safety=safety,
                         onboard=onboard)
    return Session(runner, clock, poses, None, links)
