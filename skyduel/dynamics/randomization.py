"""Domain randomization of Table I: per-drone multipliers on the nominal ``QuadrotorParams``.

``Randomization`` holds the (low, high) range of each multiplier; ``Randomization.paper()`` is Table I,
``Randomization.none()`` keeps the nominal parameters. ``Randomization.sample(num, rng)`` draws one
``ParameterMultipliers`` row per drone from a ``np.random.Generator``. Inertia and the three rate-PID gains
get one multiplier per axis; "Aero. drag" scales both drag coefficients k_xy and k_z together.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from skyduel.config import Checked, positive
from skyduel.errors import ConfigError

__all__ = ["ParameterMultipliers", "Randomization"]

Range = tuple[float, float]

# (field name, width) of every multiplier, in the order the uniform draws are consumed.
MULTIPLIER_FIELDS: tuple[tuple[str, int], ...] = (
    ("mass", 1),
    ("inertia", 3),
    ("k_eta", 1),
    ("k_m", 1),
    ("tau_mot", 1),
    ("aero_drag", 1),
    ("rate_kp", 3),
    ("rate_ki", 3),
    ("rate_kd", 3),
)
DRAWS_PER_DRONE = sum(width for _, width in MULTIPLIER_FIELDS)


@dataclasses.dataclass(frozen=True)
class Randomization(Checked):
    """Ranges of the per-drone parameter multipliers (Table I of the paper); 1.0 is nominal."""

    config_label: ClassVar[str] = "randomization."

    mass: Range = positive((1.0, 1.0))
    """Mass m multiplier."""
    inertia: Range = positive((1.0, 1.0))
    """Inertia J multiplier, drawn per axis."""
    k_eta: Range = positive((1.0, 1.0))
    """Thrust coefficient k_eta multiplier."""
    k_m: Range = positive((1.0, 1.0))
    """Moment coefficient k_m multiplier."""
    tau_mot: Range = positive((1.0, 1.0))
    """Motor time constant multiplier."""
    aero_drag: Range = positive((1.0, 1.0))
    """Aerodynamic drag (k_xy and k_z together) multiplier."""
    rate_kp: Range = positive((1.0, 1.0))
    """Rate PID K_p multiplier, drawn per axis."""
    rate_ki: Range = positive((1.0, 1.0))
    """Rate PID K_i multiplier, drawn per axis."""
    rate_kd: Range = positive((1.0, 1.0))
    """Rate PID K_d multiplier, drawn per axis."""

    def __post_init__(self) -> None:
        """Check the declared ranges (each multiplier > 0), then that every range is (low <= high)."""
        super().__post_init__()
        for name, _ in MULTIPLIER_FIELDS:
            value = getattr(self, name)
            if len(value) != 2 or not value[0] <= value[1]:
                raise ConfigError.at(name, f"must be (low, high) with 0 < low <= high, got {value!r}",
                                     self.config_label)

    @classmethod
    def paper(cls) -> Randomization:
        """The domain randomization ranges of Table I."""
        return cls(mass=(0.9, 1.1), inertia=(0.8, 1.2), k_eta=(0.8, 1.2), k_m=(0.8, 1.2), tau_mot=(0.8, 1.2),
                   aero_drag=(0.5, 2.0), rate_kp=(0.85, 1.15), rate_ki=(0.85, 1.15), rate_kd=(0.7, 1.2))

    @classmethod
    def none(cls) -> Randomization:
        """No randomization: every multiplier is 1."""
        return cls()

    @property
    def enabled(self) -> bool:
        """True when any range is wider than a point."""
        return any(getattr(self, name)[0] != getattr(self, name)[1] for name, _ in MULTIPLIER_FIELDS)

    def sample(self, num: int, rng: np.random.Generator) -> ParameterMultipliers:
        """Draw ``num`` drones' multipliers (17 uniform draws per drone, drone by drone)."""
        if num < 0:
            raise ValueError(f"num must be >= 0, got {num}")
        if not self.enabled:
            return ParameterMultipliers.ones(num)
        uniform = rng.random((num, DRAWS_PER_DRONE))
        fields: dict[str, np.ndarray] = {}
        column = 0
        for name, width in MULTIPLIER_FIELDS:
            low, high = getattr(self, name)
            values = low + (high - low) * uniform[:, column:column + width]
            fields[name] = values[:, 0].copy() if width == 1 else values.copy()
            column += width
        return ParameterMultipliers(**fields)


@dataclasses.dataclass(frozen=True)
class ParameterMultipliers:
    """Per-drone multipliers on the nominal parameters: (N,) arrays, (N, 3) for inertia and PID gains."""

    mass: np.ndarray  # (N,)
    inertia: np.ndarray  # (N, 3)
    k_eta: np.ndarray  # (N,)
    k_m: np.ndarray  # (N,)
    tau_mot: np.ndarray  # (N,)
    aero_drag: np.ndarray  # (N,) scales k_xy and k_z
    rate_kp: np.ndarray  # (N, 3)
    rate_ki: np.ndarray  # (N, 3)
    rate_kd: np.ndarray  # (N, 3)

    def __post_init__(self) -> None:
        """Convert to float64 numpy and check every field's shape against a common N."""
        sizes = set()
        for name, width in MULTIPLIER_FIELDS:
            value = np.asarray(_numpy(getattr(self, name)), dtype=np.float64)
            expected = "(N,)" if width == 1 else f"(N, {width})"
            wrong = value.ndim != 1 if width == 1 else (value.ndim != 2 or value.shape[1] != width)
            if wrong:
                raise ValueError(f"ParameterMultipliers.{name} must have shape {expected}, got {value.shape}")
            if not np.all(np.isfinite(value) & (value > 0)):
                raise ValueError(f"ParameterMultipliers.{name} must be finite and positive")
            object.__setattr__(self, name, value)
            sizes.add(value.shape[0])
        if len(sizes) > 1:
            raise ValueError(f"ParameterMultipliers fields disagree on the batch size: {sorted(sizes)}")

    @property
    def num_drones(self) -> int:
        """The batch size N."""
        return int(self.mass.shape[0])

    @classmethod
    def ones(cls, num: int) -> ParameterMultipliers:
        """Nominal multipliers (all 1) for ``num`` drones."""
        shapes = {name: (num,) if width == 1 else (num, width) for name, width in MULTIPLIER_FIELDS}
        return cls(**{name: np.ones(shape) for name, shape in shapes.items()})

    def __getitem__(self, index: Any) -> ParameterMultipliers:
        """Return the drones selected by ``index`` (mask, index array or slice)."""
        index = _numpy(index)
        return ParameterMultipliers(**{name: getattr(self, name)[index] for name, _ in MULTIPLIER_FIELDS})

    @classmethod
    def concatenate(cls, items: list[ParameterMultipliers]) -> ParameterMultipliers:
        """Stack several batches of multipliers."""
        if not items:
            raise ValueError("ParameterMultipliers.concatenate needs at least one item")
        names = [name for name, _ in MULTIPLIER_FIELDS]
        return cls(**{name: np.concatenate([getattr(item, name) for item in items]) for name in names})


def _numpy(value: Any) -> Any:
    """Convert torch tensors to numpy; leave everything else."""
    if type(value).__module__.startswith("torch"):
        return value.detach().cpu().numpy()
    return value
