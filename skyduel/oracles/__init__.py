"""Policy producers: the PPO learner and the handcrafted pursuers and evaders."""

__all__: list[str] = []
