"""The settings of PPO refinement and fine-tuning (:mod:`prism.rl.ppo`).

Kept apart from the algorithm so that reading or printing settings (``prism config``, the CLI's
help) does not import PyTorch.
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class PPOConfig:
    task: str = "PickToss"
    num_envs: int = 128
    rollout_len: int = 32               # env steps per env per iteration
    total_steps: int = 1_000_000
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip: float = 0.2
    epochs: int = 4
    minibatches: int = 4
    bptt_len: int = 16
    actor_lr: float = 1e-4
    critic_lr: float = 1e-3
    max_grad_norm: float = 1.0
    target_kl: float = 0.05
    value_coef: float = 0.5
    entropy_coef: float = 0.0
    std_min: float = 0.05               # std re-floor for exploration (robomimic's 1e-4 cannot explore)
    std_max: float = 0.2
    critic_warmup_iters: int = 2        # actor frozen while the fresh critic learns
    bc_coef: float = 0.1                # gamma in Eq. 2; 0 disables the regularizer
    bc_decay: float = 1.0               # DAPG-style gamma_k = gamma_0 * decay^k
    bc_batch: int = 32                  # demo sequences per BC minibatch
    # primitive segments of the demos the BC term imitates (empty: whole demos). Personalization
    # keeps only the primitives the new instruction leaves unchanged, e.g. ("reach", "grasp").
    bc_segments: tuple = ()
    reward_terms: dict = field(default_factory=lambda: {"task_success": 1.0})
    eval_every: int = 10                # iterations between evaluations (0: never)
    eval_episodes: int = 100
    seed: int = 0
    threads: int = 2                    # env threads per process
    torch_threads: int = 2              # PyTorch threads per process
    # data-parallel processes, each stepping num_envs / processes envs (prism.rl.data_parallel)
    processes: int = 1
    # a personalized task: the prism.intent.Intent (as a dict) whose success the task measures
    intent: dict | None = None
    # a personalized task's training episodes stop (bootstrapped) once the cube lies still off the
    # goal with the hand away (prism.sim.vec_env.BatchedEnv, stop_settled_misses); evaluations run on
    stop_settled_misses: bool = True

    def task_spec(self):
        """The TaskSpec trained on: the intent's personalized task when given, else ``task``."""
        from prism.intent.task import resolve_task
        return resolve_task(self.task, self.intent)

    @property
    def cores(self) -> int:
        """The CPU threads the training holds in all (its evaluations use them all)."""
        return self.threads * self.processes

    @property
    def steps_per_iter(self) -> int:
        return self.num_envs * self.rollout_len


def thread_counts(cores: int, processes: int = 1) -> dict:
    """The ``threads`` and ``torch_threads`` of each of ``processes`` that share ``cores`` CPU threads."""
    each = max(1, cores // processes)
    return {"threads": each, "torch_threads": each}
