"""Empirical game-theoretic analysis: payoff tables over growing populations, evaluation, PSRO, metrics."""

__all__: list[str] = []
