"""The package's import graph follows the layer table: imports point downward only (lazy ones included), and
``skyduel.egta`` knows no quadrotor (no edge to ``skyduel.game`` or ``skyduel.dynamics``).

An AST walk over every module of the package collects every ``import``/``from ... import`` anywhere in the
file (module level, inside functions, under ``TYPE_CHECKING``) and every string constant that names a
skyduel module exactly (the targets of ``importlib.import_module`` tables such as ``skyduel.oracles``'
lazy names).
"""

from __future__ import annotations

import ast
from pathlib import Path

import skyduel

PACKAGE = Path(skyduel.__file__).resolve().parent

# The layer table of the design ("the shape of the house"), bottom first; a module may import its own
# package, the base and any layer below its own. ``skyduel.matchup`` (matchup blocks, their seeding,
# outcome schemes) joins the base so that both the game and the game-agnostic egta can share it;
# ``skyduel.progress`` (progress bars) imports nothing of skyduel; ``skyduel.slots`` (per-game state of
# stateful policies) serves the dynamics' cascade as much as the oracles. ``skyduel.scorecard``
# scores policies for the reports and its verb; ``skyduel.replay`` reads a run's members or a trial log.
# ``skyduel.plugins`` (entry points, plugin modules) serves every registry, the meta-solvers' first.
BASE = ("skyduel", "skyduel.policy", "skyduel.errors", "skyduel.io", "skyduel.config", "skyduel.matchup",
        "skyduel.progress", "skyduel.slots", "skyduel.plugins")
LAYERS: tuple[tuple[str, ...], ...] = (
    ("skyduel.dynamics",),
    ("skyduel.game",),
    ("skyduel.meta_solvers",),
    ("skyduel.egta",),
    ("skyduel.oracles",),
    ("skyduel.hardware",),  # uses game, dynamics, oracles
    ("skyduel.scorecard",),  # the scorecard of a policy, for the reports and its verb
    ("skyduel.reports",),
    ("skyduel.runner", "skyduel.replay"),  # replay: engagements of a run's members or a trial log
    # Above the runner (the design sketch had it below): besides the Ray executor it ships the runner's
    # work to executors (ExecutorWorld, member artifacts, worker options) and runs sweeps of runs.
    ("skyduel.distributed",),
    ("skyduel.cli",),
)
# Edges the design forbids although they point down the table: egta talks to games through protocols.
FORBIDDEN = {"skyduel.egta": ("skyduel.game", "skyduel.dynamics")}
UNCHECKED: tuple[str, ...] = ()  # modules whose own imports are not checked (none)
PENDING: tuple[tuple[str, str], ...] = ()  # allowed upward edges (none)


def _module_name(path: Path) -> str:
    """Dotted module name of a file of the package."""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _within(name: str, prefix: str) -> bool:
    """Whether module ``name`` is ``prefix`` or inside it."""
    return name == prefix or name.startswith(prefix + ".")


def _group(name: str) -> str | None:
    """The most specific entry of BASE or LAYERS that ``name`` belongs to."""
    candidates = [entry for layer in LAYERS for entry in layer if _within(name, entry)]
    if candidates:
        return max(candidates, key=len)
    return name if name in BASE else None


def _rank(name: str) -> int:
    """Layer index of ``name`` (-1: the base)."""
    group = _group(name)
    assert group is not None, f"{name} is in no layer of the table; add it to LAYERS or BASE"
    for index, layer in enumerate(LAYERS):
        if group in layer:
            return index
    return -1


def _imports(module: str, path: Path) -> set[str]:
    """Every skyduel module that ``module`` imports anywhere in its file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names if f"{base}.{alias.name}" in MODULES)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in MODULES:
            found.add(node.value)
    return {name for name in found if _within(name, "skyduel")}


def _violations() -> list[str]:
    """``importer -> imported (why)`` for every edge the table forbids."""
    bad = []
    for module, path in MODULES.items():
        if any(_within(module, prefix) for prefix in UNCHECKED):
            continue
        own = _group(module)
        for target in sorted(_imports(module, path)):
            if _group(target) == own or target in BASE:
                continue
            for source, targets in FORBIDDEN.items():
                if _within(module, source) and any(_within(target, t) for t in targets):
                    bad.append(f"{module} -> {target} (forbidden for {source})")
            pending = any(_within(module, a) and _within(target, b) for a, b in PENDING)
            if _rank(target) > _rank(module) and not pending:
                bad.append(f"{module} -> {target} (upward: layer {_rank(module)} imports layer "
                           f"{_rank(target)})")
    return bad


def test_every_module_is_in_a_layer() -> None:
    assert len(MODULES) > 100
    missing = [name for name in MODULES if _group(name) is None]
    assert not missing, missing


def test_imports_point_downward_and_egta_knows_no_quadrotor() -> None:
    assert _violations() == []


def test_the_walk_sees_lazy_and_string_imports() -> None:
    """The checker is not blind: it finds a function-level import and an importlib-table string."""
    game_users = {name for name in MODULES if "skyduel.game.matchups" in _imports(name, MODULES[name])}
    assert "skyduel.oracles" in game_users  # oracles' lazy ``play_matchup`` (a string in a table)
    assert "skyduel.game" in _imports("skyduel.scorecard", MODULES["skyduel.scorecard"])  # in a function
    assert "skyduel.egta" not in {_group(name) for name in game_users}
