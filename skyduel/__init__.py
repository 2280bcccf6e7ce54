"""skyduel: game-theoretic population training of agile quadrotor controllers for 1v1 pursuit-evasion.

Subpackages: ``dynamics`` (batched quadrotor simulator), ``game`` (the pursuit-evasion Markov game),
``oracles`` (PPO and handcrafted policies), ``meta_solvers`` (uniform, latest, Hedge, Nash, ...),
``egta`` (empirical game, PSRO loop, metrics, reports) and ``hardware`` (Crazyflie flights).
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
