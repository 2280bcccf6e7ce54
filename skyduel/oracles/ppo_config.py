"""``PPOConfig``: the PPO oracle's hyper-parameters; the paper's preset and one sized for a 2-core CPU.

Torch-free (``skyduel.oracles.ppo`` imports torch), so that run configs can hold a ``PPOConfig`` without
importing the learner; ``skyduel.oracles.ppo.config`` re-exports it."""

from __future__ import annotations

import dataclasses
from typing import Literal

from skyduel.config import Checked, bounded, choice, non_negative, positive
from skyduel.errors import ConfigError, UnknownNameError
from skyduel.oracles.geofence_config import GeofenceConfig

__all__ = ["PRESETS", "PPOConfig", "preset"]

WarmStartMode = Literal["full", "policy", "fresh"]


@dataclasses.dataclass(frozen=True)
class PPOConfig(Checked):
    """Hyper-parameters of one PPO best-response run (paper "Policy and reward parameters")."""

    actor_hidden: tuple[int, ...] = bounded((512, 256, 256, 128), 1, nonempty=True)
    """Hidden layer widths of the actor MLP (ELU activations)."""
    critic_hidden: tuple[int, ...] = bounded((512, 256, 256, 128), 1, nonempty=True)
    """Hidden layer widths of the critic MLP (ELU activations)."""
    init_std: float = positive(1.0)
    """Initial standard deviation of the Gaussian actor (state independent, learned as a log-std)."""
    learning_rate: float = positive(2e-4)
    """Initial Adam learning rate; the KL-adaptive schedule moves it per mini-batch."""
    schedule: Literal["adaptive", "fixed"] = choice("adaptive", "adaptive", "fixed")
    """"adaptive": rsl_rl's KL rule (lr / 1.5 when KL > 2 x target, x 1.5 when KL < target / 2)."""
    desired_kl: float = positive(0.016)
    """Target KL divergence between the rollout policy and the updated one, per mini-batch."""
    min_learning_rate: float = positive(1e-5)
    """Lower clamp of the adaptive learning rate (rsl_rl)."""
    max_learning_rate: float = positive(1e-2)
    """Upper clamp of the adaptive learning rate (rsl_rl)."""
    num_epochs: int = bounded(5, 1)
    """Passes over each rollout."""
    num_mini_batches: int = bounded(8, 1)
    """Mini-batches per epoch (one shuffle of the rollout reused across epochs, as rsl_rl)."""
    own_out_of_bounds: Literal["truncation", "termination"] = choice("truncation", "truncation",
                                                                     "termination")
    """How the learner's value target treats a game it ends by leaving the arena itself. "truncation" (the
    paper, "Termination and truncation"): bootstrapped with the critic on the out-of-arena observation, so
    the flight out costs ``kappa_b`` minus whatever the critic extrapolates beyond the wall, a value it is
    never fitted on (measured with ``papers/amspbh/scripts/exit_values.py``: the quick default's first
    pursuer, where its generation-1 training starts, bootstraps its flights out with V = +1.3 on average,
    +4.3 at the 90th percentile, where V before a capture is 7.9; its first evader with V = -6.9, which
    makes a flight out cost more than a capture). "termination": bootstrap value 0, so the flight out
    forfeits the rest of the game, as it does under the evaluation protocol (a flight out loses the game).
    The opponent's flight out and the timeout stay truncations either way; the environment's
    ``terminated``/``truncated`` flags are unchanged. On the quick default's generation-1 pursuer it changed
    neither the training games' flights out nor the held-out scores beyond their spread over learner seeds
    (``papers/amspbh/README.md``, "Other changes tried and not kept")."""
    opponent_out_of_bounds_reward: float = non_negative(0.0)
    """Reward the learner gets when its opponent leaves the arena (the game ends and, as the paper's
    truncation, is still bootstrapped). 0 (default): the paper, which rewards neither agent for the other's
    flight out ("Rewards": it "encouraged policies that force boundary violations"). Above 0, the learner's
    return follows the evaluation's win rule, under which the opponent's flight out is a win: a learned evader
    is paid for luring a pursuer out, as a fresh exploiter does by chance (an option for the robustness
    experiments of ``papers/amspbh/README.md``; ``kappa_b`` = 10 mirrors the own flight out's penalty). At
    10 on the quick default the evaders learned to lure FRPN out and the pursuers to resist that in
    training (seed 0's logs), yet on seeds 0-2 the pursuer agents still flew out against APF (0.00-0.27
    captured); only the evaders' held-out margin gained."""
    retention_coef: float = non_negative(0.0)
    """Weight of the retention term in a warm-started best response (``skyduel.oracles.ppo.retention``):
    on the states of games against the opponents its predecessor already faced, the PPO loss adds this
    times the KL divergence from the predecessor's mean action to the learner's, at the learner's own
    action noise. 0 (default): the paper, nothing retained. In a run, "already faced" reads the warm-start
    member's record (``member.json``: the opponents it trained against); ``skyduel train --warm-start``
    retains every opponent."""
    geofence: GeofenceConfig | None = None
    """The smooth geofence filter on the actor's action (``skyduel.oracles.ppo.geofence``), applied while
    it trains and in the deployed actor; None (default): the paper's actor, no filter."""
    gamma: float = bounded(0.99, 0, 1)
    """Discount per 50 Hz policy step; the paper does not state it, 0.99 is the rsl_rl/Isaac Lab default."""
    lam: float = bounded(0.95, 0, 1)
    """GAE lambda."""
    clip: float = positive(0.2)
    """PPO ratio clip, reused for value clipping in return units (rsl_rl)."""
    entropy_coef: float = non_negative(0.001)
    """Weight of the entropy bonus."""
    value_coef: float = non_negative(1.0)
    """Weight of the value loss."""
    clip_value_loss: bool = True
    """Clip the value update around the rollout's value estimate."""
    max_grad_norm: float = positive(1.0)
    """Gradient-norm clip (rsl_rl default 1.0)."""
    normalize_advantages: bool = True
    """Normalize advantages over the whole rollout before the update."""
    normalize_observations: bool = True
    """Empirical observation normalization inside the model (so an exported policy carries it)."""
    num_envs: int = bounded(6144, 1)
    """Parallel games simulated for the learner."""
    rollout_steps: int = bounded(24, 1)
    """Policy steps per environment per rollout; 24 is the Isaac Lab / rsl_rl default (0.48 s at 50 Hz)."""
    frames: int = bounded(50_000_000, 0)
    """Learner frames (environment steps summed over games) per best response."""
    warm_start_mode: WarmStartMode = choice("full", "full", "policy", "fresh")
    """What a warm start loads: "full" agent (paper), "policy" with a reset optimizer, or "fresh"."""
    device: str = "cpu"
    """Torch device of the learner and of the game ("cuda" runs the game on torch tensors)."""
    torch_threads: int = bounded(1, 1)
    """Torch CPU threads; one avoids the 4x OpenMP collapse on a shared 2-core machine."""
    fused_optimizer: bool = False
    """Adam as one fused kernel (float rounding differs from the default multi-tensor Adam, which equals
    torch's per-parameter loop bit for bit; about 5% of the update on a CPU)."""
    compile_update: bool = False
    """torch.compile the PPO loss forward and backward (the update runs 1.37x as fast as eager on the
    reference CPU, ``benchmarks/README.md``; one compile per process and shape, 10 s to 2 min)."""
    update_precision: Literal["float32", "bfloat16", "auto"] = choice("float32", "float32", "bfloat16",
                                                                        "auto")
    """Precision of the hidden layers in the PPO update's forward and backward (``ppo_losses``):
    "float32" (default), or "bfloat16" (mixed precision: float32 parameters, Adam, loss, action mean and
    value; the hidden layers' inputs, weights and activations rounded to bfloat16, their matmuls
    accumulating in float32). Rollouts, checkpoint scoring and the deployed actor stay float32. On a CPU
    with AVX-512 BF16 the compiled update runs about 1.6x as fast (``benchmarks/README.md``); on one
    without, bfloat16 matmuls are emulated and slower (a warning says so). "auto": bfloat16 where the
    device multiplies it natively, float32 elsewhere (``skyduel.oracles.ppo.precision``), so the same
    config trains with other roundings on another CPU type."""
    selection_points: int = bounded(0, 0)
    """0: the best response is the agent after all frames (the paper). N > 0: train in N equal segments,
    score the deterministic actor after each by its win rate against the training mixture and keep the
    best checkpoint (``skyduel.oracles.ppo.selection``)."""
    selection_games: int = bounded(256, 1)
    """Games per condition (the same ones for every checkpoint) that score one checkpoint."""
    selection_conditions: tuple[str, ...] = choice(("training",), "training", "evaluation", nonempty=True)
    """Game conditions the checkpoints are scored under (mean win rate): ``training`` (randomized spawn and
    dynamics) and/or ``evaluation`` (the paper's evaluation spawn, nominal dynamics)."""
    selection_rule: Literal["mixture", "mixture_then_worst"] = choice("mixture", "mixture",
                                                                      "mixture_then_worst")
    """Which scored checkpoint is kept: ``mixture``, the highest win rate against the training mixture;
    ``mixture_then_worst``, each opponent scored on its own share of the games, and among the checkpoints
    within ``selection_tolerance`` of the best mixture win rate the one with the best worst-opponent win
    rate (``skyduel.oracles.ppo.selection``)."""
    selection_tolerance: float = bounded(0.03, 0, 1)
    """How far below the best mixture win rate a checkpoint may score and still be kept by
    ``mixture_then_worst`` (0.03: about the standard error of a win rate near 0.9 over 256 games; the
    quick default uses 0.05, 1.5-2.5 standard errors of the difference of two checkpoints' mixture scores
    when 256 games per condition are spread over two to four opponents)."""
    selection_finalists: int = bounded(0, 0)
    """0: the kept checkpoint is chosen on the first scores. K > 0: the K checkpoints the rule ranks first
    are scored again on ``selection_final_games`` fresh games per condition and the rule chooses among them
    on both scorings pooled (the best of many noisy scores overstates its checkpoint)."""
    selection_final_games: int = bounded(512, 1)
    """Games per condition of a finalist's second scoring."""
    selection_sequential: bool = False
    """False: every checkpoint plays all ``selection_games`` per condition. True: checkpoints are scored in
    rounds of ``selection_round_games`` per condition (at most ``ceil(selection_games /
    selection_round_games)``, the same games for every checkpoint): after training the first for every
    checkpoint, then the others raced among the checkpoints still open (a round of all of them in one
    batched game), each dropped once the upper end of
    its ``selection_confidence`` interval plus ``selection_tolerance`` is below the lower end of the best
    open one's, so neither rule could keep it (``skyduel.oracles.ppo.sequential``). The selection record
    counts each checkpoint's rounds and the games spent."""
    selection_round_games: int = bounded(64, 1)
    """Games per condition of one round of sequential scoring."""
    selection_confidence: float = bounded(0.95, 0, 1, low_open=True, high_open=True)
    """Confidence level of the Wilson intervals that resolve a checkpoint worse (sequential scoring)."""

    def __post_init__(self) -> None:
        """Check the declared ranges, then the learning-rate clamps and the mini-batch size."""
        super().__post_init__()
        if self.min_learning_rate > self.max_learning_rate:
            raise ConfigError.at("min_learning_rate", "must not exceed max_learning_rate "
                                 f"({self.min_learning_rate} > {self.max_learning_rate})")
        if self.num_envs * self.rollout_steps < self.num_mini_batches:
            raise ConfigError.at("num_mini_batches", f"{self.num_mini_batches} exceeds the rollout size "
                                 f"{self.num_envs * self.rollout_steps}")

    @property
    def frames_per_rollout(self) -> int:
        """Learner frames collected per rollout (``num_envs * rollout_steps``)."""
        return self.num_envs * self.rollout_steps

    @classmethod
    def paper(cls) -> PPOConfig:
        """The paper's settings: [512,256,256,128] ELU, lr 2e-4, KL 0.016, 6144 envs, 50M frames."""
        return cls()

    @classmethod
    def cpu(cls) -> PPOConfig:
        """Settings sized for a shared 2-core CPU with one torch thread.

        What changes and why: the update of a [512,256,256,128] actor-critic costs ~225 us per frame on one
        core against ~30 us for [128,128] (measured), so the networks shrink to [128,128] and a generation
        of a few million frames fits in minutes rather than hours. 6144 games would make each rollout
        147k frames, and updates would be too rare for a short run; 1024 games x 24 steps (24.6k frames,
        8 mini-batches of ~3k) keep the numpy game's vectorization efficient (chunks of ~1-4k drones) while
        updating about every second. The learning rate starts higher (1e-3) because the KL rule then finds
        its level within a few mini-batches instead of spending the short run climbing from 2e-4; every
        other PPO setting (KL target, epochs, clip, GAE, entropy, value scale) is the paper's.
        """
        return cls(actor_hidden=(128, 128), critic_hidden=(128, 128), learning_rate=1e-3,
                   num_envs=1024, rollout_steps=24, frames=10_000_000)


PRESETS = {"paper": PPOConfig.paper, "cpu": PPOConfig.cpu}


def preset(name: str) -> PPOConfig:
    """Return the preset config called ``name`` ("paper" or "cpu")."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise UnknownNameError(f"unknown PPO preset {name!r}; known presets: {', '.join(PRESETS)}") from None
