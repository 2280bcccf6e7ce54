"""The 1v1 pursuit-evasion Markov game: config, vectorized environment, observations, rewards."""

__all__: list[str] = []
