"""The run's method: which meta-solver turns win rates into opponent mixtures, and the opponent mode.

``MethodConfig`` is the ``[method]`` table of a run config; ``METHOD_PRESETS`` holds the paper's three
methods (paper, Sec. "Population-Based Training"), and ``method_preset`` builds a preset or a population
method over any registered meta-solver (``nash``, ``prd``, ``rm``, ``alpharank``, ...).
``skyduel.runner.config`` re-exports every name here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

from skyduel import config as config_io
from skyduel.config import Checked, bounded, named
from skyduel.egta.oracle import OpponentMode
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.meta_solvers import Hedge, Latest, MetaSolver, Uniform, meta_solver_class
from skyduel.meta_solvers import get as get_meta_solver
from skyduel.meta_solvers import names as meta_solver_names

__all__ = ["METHOD_PRESETS", "MethodConfig", "known_meta_solvers", "method_preset"]


def known_meta_solvers() -> tuple[str, ...]:
    """Return the registered meta-solver names (``skyduel.meta_solvers.register_meta_solver`` adds more)."""
    return tuple(meta_solver_names())


@dataclasses.dataclass(frozen=True)
class MethodConfig(Checked):
    """How opponent mixtures are formed: the meta-solver (with its parameters) and the opponent mode.

    TOML: ``[method]`` ``name = "amspbh"`` alone is that preset; ``[method.meta_solver]`` holds the
    solver's registry name and parameters (``name = "hedge"``, ``gamma = 0.5``; a table without ``name``
    overrides the preset's solver). Files written before the typed form (``meta_solver = "hedge"`` and a
    ``params`` table beside it) load as before.
    """

    config_label: ClassVar[str] = "method."

    name: str = "amspbh"
    """Label of the method (a preset name or a custom one), used in reports."""
    meta_solver: MetaSolver = dataclasses.field(default_factory=Hedge, metadata=named(meta_solver_class))
    """The registered meta-solver turning win rates into an opponent mixture (default: Hedge(0.7, 2))."""
    opponents: OpponentMode = OpponentMode.POPULATION
    """Population (AMSPBH, AMSPB) or latest opponent incl. the same generation (AMSDRL)."""
    anchor_weight: float = bounded(0.0, 0.0, 1.0)
    """Least total weight of the handcrafted opponents in every mixture after pretraining (0: the paper)."""

    @classmethod
    def resolve_table(cls, data: Mapping[str, Any], path: str = "method") -> dict[str, Any]:
        """Expand a ``[method]`` table: a preset ``name`` without a solver, and the older ``params`` form."""
        data = dict(data)
        solver = data.get("meta_solver")
        params = data.pop("params", None)
        if solver is None and data.get("name") in METHOD_PRESETS:
            preset = config_io.to_dict(METHOD_PRESETS[data["name"]])
            data = {**preset, **data, "meta_solver": preset["meta_solver"]}
        elif isinstance(solver, Mapping) and "name" not in solver and data.get("name") in METHOD_PRESETS:
            preset = config_io.to_dict(METHOD_PRESETS[data["name"]])
            data = {**preset, **data, "meta_solver": {**preset["meta_solver"], **solver}}
        if params is not None:
            if not isinstance(params, Mapping):
                raise ConfigError(f"{path}.params: expected a table, got {type(params).__name__}")
            solver = data.get("meta_solver", "hedge")
            solver = {"name": solver} if isinstance(solver, str) else solver
            if not isinstance(solver, Mapping) or not isinstance(solver.get("name"), str):
                raise ConfigError(f"{path}.meta_solver: expected a name or a table with a 'name' key, "
                                  f"got {solver!r}")
            merged = {**solver, **params}
            data["meta_solver"] = config_io.from_dict(meta_solver_class(merged.pop("name")), merged,
                                                      f"{path}.params")
        return data


METHOD_PRESETS: dict[str, MethodConfig] = {
    "amspbh": MethodConfig("amspbh", Hedge(gamma=0.7, eta=2.0)),
    "amspb": MethodConfig("amspb", Uniform()),
    "amsdrl": MethodConfig("amsdrl", Latest(), OpponentMode.LATEST_SEQUENTIAL),
}
"""The paper's three methods (Hedge at its nominal gamma_h 0.7, eta_h 2; uniform; latest opponent)."""


def method_preset(name: str, **params: Any) -> MethodConfig:
    """Return the method preset ``name`` (amspbh, amspb, amsdrl) or a population method over a meta-solver.

    ``params`` override the meta-solver's parameters (e.g. ``method_preset("amspbh", gamma=0.5, eta=1)``).
    """
    if name in METHOD_PRESETS:
        preset = METHOD_PRESETS[name]
        solver = preset.meta_solver
        if params:
            solver = get_meta_solver(solver.name, **{**config_io.to_dict(solver), **params})
        return dataclasses.replace(preset, meta_solver=solver)
    if name in known_meta_solvers():
        return MethodConfig(name, get_meta_solver(name, **params))
    raise UnknownNameError(f"unknown method {name!r}; known: {', '.join(sorted(METHOD_PRESETS))} "
                           f"or a meta-solver: {', '.join(known_meta_solvers())}")
