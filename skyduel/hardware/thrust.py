"""Collective thrust in newtons -> the Crazyflie's 16-bit thrust command, per platform.

Assumptions (stated, to be re-identified on a new vehicle):
- Battery compensation is on (the firmware default on the 2.1 Brushless and on recent CF2.1 firmware), so
  a motor command ``u`` produces a force close to ``u / 65535 * THRUST_MAX`` independent of the battery
  voltage; without compensation the force drops with the voltage and the mapping over-estimates thrust.
- With the PID controller the collective thrust command goes to every motor (roll/pitch/yaw corrections
  are added on top), so ``u = F_total / (4 THRUST_MAX) * 65535``.
- ``THRUST_MAX`` per motor: 0.2 N on the 2.1 Brushless (firmware ``platform_defaults_cf21bl.h``),
  0.12 N on the brushed CF2.1 (firmware ``platform_defaults_cf2.h``, 16 mm motors and 45 mm props).
"""

from __future__ import annotations

import enum
import math

from skyduel.errors import ConfigError

__all__ = ["LEGACY_THRUST_CAP", "Platform", "thrust_command", "thrust_newton"]

THRUST_COMMAND_MAX = 65535
LEGACY_THRUST_CAP = 60000  # the legacy RPYT commander caps thrust at 60000 (cflib send_setpoint docstring)


class Platform(str, enum.Enum):
    """Crazyflie variants the link can drive, valued by their firmware platform name."""

    CF21_BRUSHLESS = "cf21bl"
    CF21 = "cf2"

    @property
    def thrust_max_per_motor(self) -> float:
        """Largest thrust of one motor at full command [N] (firmware platform defaults)."""
        return {"cf21bl": 0.2, "cf2": 0.12}[self.value]

    @property
    def requires_arming(self) -> bool:
        """The Brushless refuses to spin its motors until armed through the supervisor."""
        return self is Platform.CF21_BRUSHLESS

    @classmethod
    def parse(cls, value: str | Platform) -> Platform:
        """Return the platform named ``value`` or raise ``ConfigError`` listing the known names."""
        try:
            return cls(value)
        except ValueError:
            known = ", ".join(member.value for member in cls)
            raise ConfigError(f"platform {value!r} is unknown; known platforms: {known}") from None


def thrust_command(thrust_newton: float, platform: Platform, cap: int = THRUST_COMMAND_MAX) -> int:
    """Map a collective thrust [N] to the 16-bit command, clamped to ``[0, cap]``."""
    if not math.isfinite(thrust_newton):
        raise ValueError(f"thrust must be finite, got {thrust_newton!r}")
    command = thrust_newton / (4.0 * platform.thrust_max_per_motor) * THRUST_COMMAND_MAX
    return int(min(max(round(command), 0), cap))


def thrust_newton(command: int, platform: Platform) -> float:
    """Inverse of ``thrust_command``: the collective thrust [N] a 16-bit command asks for."""
    return float(command) / THRUST_COMMAND_MAX * 4.0 * platform.thrust_max_per_motor
