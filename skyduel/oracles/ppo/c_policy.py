"""The exported C policy on the host: compiled with the system C compiler, loaded with ctypes as a ``Policy``.

``compile_c_policy(directory)`` builds the files ``export_c`` wrote (plus a small host-only shim with
batched loops, so one ctypes call serves a batch) into a shared library with
``gcc -std=c99 -Wall -Wextra -Werror -O2``; ``load_c_policy`` returns a ``CPolicy`` whose ``act`` runs
the very C code the Crazyflie app runs, and ``c_observe`` the C observation builder.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from skyduel.errors import ConfigError
from skyduel.oracles.ppo.c_export import C_FILES, MANIFEST
from skyduel.policy import Role

__all__ = ["HOST_FLAGS", "CPolicy", "c_compiler", "compile_c_policy", "load_c_policy"]

HOST_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2")
"""Flags the exported files must compile cleanly with."""

_SHIM = """\
/* Host-only batch loops for ctypes (not part of the onboard export). */
#include "skyduel_observation.h"
#include "skyduel_policy.h"

void skyduel_host_act_batch(const float *obs, float *actions, long count);
void skyduel_host_observe_batch(const float *state, const float *opponent, float *obs, long count);
void skyduel_host_command_batch(const float *actions, float *commands, long count);

void skyduel_host_act_batch(const float *obs, float *actions, long count)
{
    long row;
    for (row = 0; row < count; ++row) {
        skyduel_policy_act(obs + row * SKYDUEL_OBS_DIM, actions + row * SKYDUEL_ACTION_DIM);
    }
}

/* commands rows: roll, pitch, yaw rate [rad/s], collective thrust [N]. */
void skyduel_host_command_batch(const float *actions, float *commands, long count)
{
    long row;
    for (row = 0; row < count; ++row) {
        skyduel_action_to_command(actions + row * 4, commands + row * 4, commands + row * 4 + 3);
    }
}

/* state rows: position, quaternion (w, x, y, z), velocity, omega (13); opponent rows: position, velocity. */
void skyduel_host_observe_batch(const float *state, const float *opponent, float *obs, long count)
{
    long row;
    for (row = 0; row < count; ++row) {
        const float *own = state + row * 13;
        const float *other = opponent + row * 6;
        skyduel_observe(own, own + 3, own + 7, own + 10, other, other + 3, obs + row * 24);
    }
}
"""


def c_compiler() -> str | None:
    """The host C compiler (``$CC`` or ``gcc``), or None when none is installed."""
    return shutil.which(os.environ.get("CC", "gcc"))


def _check_sources(directory: Path) -> dict[str, Any]:
    """The manifest of an exported directory (or its ``src``); ``ConfigError`` if files are missing."""
    if not (directory / MANIFEST).is_file() and (directory / "src" / MANIFEST).is_file():
        directory = directory / "src"
    missing = [name for name in (*C_FILES, MANIFEST) if not (directory / name).is_file()]
    if missing:
        raise ConfigError(f"{directory} is not an exported C policy: missing {', '.join(missing)}")
    manifest = json.loads((directory / MANIFEST).read_text())
    manifest["directory"] = str(directory)
    return manifest


def compile_c_policy(directory: str | Path, output: str | Path | None = None,
                     flags: tuple[str, ...] = HOST_FLAGS) -> Path:
    """Compile the exported C files of ``directory`` into a shared library; return its path.

    Without ``output`` the library goes to a cache folder in the temp directory named by the hash of the
    sources, flags and compiler (a second load of the same export reuses it). Raises ``ConfigError`` with
    the compiler's message when it fails or when no compiler is installed.
    """
    manifest = _check_sources(Path(directory))
    source = Path(manifest["directory"])
    compiler = c_compiler()
    if compiler is None:
        raise ConfigError("no C compiler found (install gcc or set CC) to build the exported C policy")
    sources = [source / "skyduel_policy.c", source / "skyduel_observation.c"]
    digest = hashlib.sha256("\0".join([compiler, *flags, _SHIM]).encode())
    for path in (*sources, source / "skyduel_policy.h", source / "skyduel_observation.h"):
        digest.update(path.read_bytes())
    build = Path(output) if output is not None else \
        Path(tempfile.gettempdir()) / f"skyduel-c-policy-{digest.hexdigest()[:20]}"
    library = build / "libskyduel_policy.so"
    if output is None and library.is_file():
        return library
    build.mkdir(parents=True, exist_ok=True)
    shim = build / "skyduel_host.c"
    shim.write_text(_SHIM)
    partial = build / f"libskyduel_policy.{os.getpid()}.so"  # renamed when complete: safe to share
    command = [compiler, *flags, "-fPIC", "-shared", "-I", str(source), "-o", str(partial),
               *map(str, sources), str(shim), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise ConfigError(f"compiling the C policy failed: {' '.join(command)}\n{result.stderr.strip()}")
    os.replace(partial, library)
    return library


class CPolicy:
    """The exported C actor (normalizer, MLP, clamp) as a stateless batched ``Policy`` through ctypes."""

    def __init__(self, library: str | Path, role: Role | str, name: str = "c-policy",
                 manifest: dict[str, Any] | None = None) -> None:
        """Load ``library`` (built by ``compile_c_policy``) for ``role``."""
        self.library_path = Path(library)
        self._library = ctypes.CDLL(str(self.library_path))
        pointer = ctypes.POINTER(ctypes.c_float)
        self._act = self._library.skyduel_host_act_batch
        self._act.argtypes = [pointer, pointer, ctypes.c_long]
        self._act.restype = None
        self._observe = self._library.skyduel_host_observe_batch
        self._observe.argtypes = [pointer, pointer, pointer, ctypes.c_long]
        self._observe.restype = None
        self._command = self._library.skyduel_host_command_batch
        self._command.argtypes = [pointer, pointer, ctypes.c_long]
        self._command.restype = None
        self.role = Role(role)
        self.name = name
        self.manifest = dict(manifest or {})

    @property
    def obs_size(self) -> int:
        """Observation width the C actor expects (24)."""
        return 24

    def act(self, obs: Any, index: Any | None = None) -> Any:
        """Return actions (M, 4) in [-1, 1] for observations (M, 24); torch in -> torch out."""
        tensor = obs if hasattr(obs, "detach") else None
        array = np.ascontiguousarray(tensor.detach().cpu().numpy() if tensor is not None else obs,
                                     dtype=np.float32)
        if array.ndim != 2 or array.shape[1] != 24:
            raise ValueError(f"{self.name}: expected observations (M, 24), got {array.shape}")
        actions = np.empty((array.shape[0], 4), dtype=np.float32)
        self._act(_pointer(array), _pointer(actions), array.shape[0])
        if tensor is not None:
            import torch

            return torch.from_numpy(actions).to(device=tensor.device, dtype=tensor.dtype)
        return actions

    def observe(self, state: np.ndarray, opponent: np.ndarray) -> np.ndarray:
        """C observations (M, 24) of rows ``[pos, quat wxyz, vel, omega]`` (M, 13) facing ``[pos, vel]``."""
        state = np.ascontiguousarray(state, dtype=np.float32)
        opponent = np.ascontiguousarray(opponent, dtype=np.float32)
        if state.ndim != 2 or state.shape[1] != 13 or opponent.shape != (state.shape[0], 6):
            raise ValueError(f"observe: expected (M, 13) and (M, 6), got {state.shape} and {opponent.shape}")
        obs = np.empty((state.shape[0], 24), dtype=np.float32)
        self._observe(_pointer(state), _pointer(opponent), _pointer(obs), state.shape[0])
        return obs

    def command(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The C action mapping: (rates (M, 3) [rad/s], thrust (M,) [N]) of actions (M, 4)."""
        actions = np.ascontiguousarray(actions, dtype=np.float32)
        if actions.ndim != 2 or actions.shape[1] != 4:
            raise ValueError(f"command: expected actions (M, 4), got {actions.shape}")
        commands = np.empty((actions.shape[0], 4), dtype=np.float32)
        self._command(_pointer(actions), _pointer(commands), actions.shape[0])
        return commands[:, :3], commands[:, 3]

    def reset(self, mask: Any | None = None, rng: Any | None = None) -> None:
        """Nothing to reset: the policy keeps no per-game state."""

    def __repr__(self) -> str:
        """Name, role and library."""
        return f"CPolicy(name={self.name!r}, role={self.role.value!r}, library={str(self.library_path)!r})"


def _pointer(array: np.ndarray) -> Any:
    """A ``float *`` to a contiguous float32 array."""
    return array.ctypes.data_as(ctypes.POINTER(ctypes.c_float))


def load_c_policy(directory: str | Path, role: Role | str | None = None, name: str | None = None) -> CPolicy:
    """Compile the exported C policy in ``directory`` and load it; check ``role`` if given."""
    manifest = _check_sources(Path(directory))
    if role is not None and Role(role).value != manifest["role"]:
        raise ConfigError(f"{directory}: holds a {manifest['role']} C policy, a {Role(role).value} was "
                          "asked for")
    library = compile_c_policy(directory)
    return CPolicy(library, manifest["role"], name or manifest["name"], manifest)
