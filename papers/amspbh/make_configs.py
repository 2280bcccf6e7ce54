"""Write the run configs of every AMSPBH experiment at full and quick scale (``configs/``).

Full scale is the paper's: 13 generations, 50M frames per oracle on 6144 environments (GPU), ~600
episodes per matchup before each generation, 1024 per matchup in the final evaluation; 3 seeds per method
are run by passing ``--seed 0/1/2``. Quick scale runs on a 2-core CPU. Run ``python make_configs.py``
after changing a preset; the TOML files are committed.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from skyduel.runner import EvaluationConfig, PretrainConfig, RunConfig, method_preset, quick_default

HERE = Path(__file__).parent / "configs"
METHODS = ("amspbh", "amspb", "amsdrl", "nash")  # nash: PSRO's reference meta-solver
# Hedge ablation grid (gamma_h, eta_h): the paper ablates both around the nominal (0.7, 2) and names
# (0.7, 0.5) as its outlier; it does not list the grid, so this one brackets both on each axis.
ABLATION_GAMMAS = (0.5, 0.7, 0.9)
ABLATION_ETAS = (0.5, 1.0, 2.0, 4.0)


def full(method: str) -> RunConfig:
    """The paper's scale on one CUDA GPU."""
    return RunConfig(method=method_preset(method), generations=13, frames_per_oracle=50_000_000,
                     num_envs=6144, device="cuda", ppo_preset="paper",
                     pretrain=PretrainConfig(frames=50_000_000),
                     evaluation=EvaluationConfig(training_episodes=600, final_episodes=1024, num_envs=16384))


def quick(method: str) -> RunConfig:
    """The embedded quick default (``skyduel run`` without a config) for ``method``."""
    return quick_default(method)


def configs() -> dict[Path, str]:
    """Every config's TOML text by its path under ``HERE``."""
    texts = {}
    for scale, build in (("full", full), ("quick", quick)):
        for method in METHODS:
            texts[HERE / scale / f"{method}.toml"] = build(method).to_toml()
        for gamma in ABLATION_GAMMAS:
            for eta in ABLATION_ETAS:
                name = f"hedge-g{gamma:g}-e{eta:g}"
                method = dataclasses.replace(method_preset("amspbh", gamma=gamma, eta=eta), name=name)
                config = build("amspbh").with_changes(method=method)
                texts[HERE / scale / "ablation" / f"{name}.toml"] = config.to_toml()
    return texts


def main() -> None:
    """Write every config."""
    for path, text in configs().items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


if __name__ == "__main__":
    main()
