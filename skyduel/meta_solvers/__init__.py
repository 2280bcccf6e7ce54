"""Meta-solvers that turn an empirical game into opponent mixtures: uniform, latest, Hedge, Nash, ..."""

__all__: list[str] = []
