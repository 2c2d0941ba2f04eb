"""`prism bench ppo`: end-to-end refinement throughput vs Stable-Baselines3's PPO, same env and budget.

Both sides step the same BatchedEnv (SB3 through an adapter from the Gymnasium vector API to SB3's
VecEnv), with the same number of envs, rollout length, epochs and total steps, measured in one run.

Each side's time is also split into env stepping, the rest of collection (policy inference and
rollout storage), the update, and what is left (logging, checkpoints). Env stepping is the same work
on both sides, so ``sb3 total / prism env stepping`` bounds the ratio PRISM could reach with a policy
and an update that cost nothing: ``ratio_vs_sb3_upper_bound``.

A tighter bound counts the matrix-multiply FLOPs PRISM's rollouts and updates must do (from the
weight shapes and the steps each trained on) and divides them by this machine's fp32 matmul peak,
measured in the same run: ``ratio_vs_sb3_at_matmul_peak`` is the ratio a PRISM whose every FLOP ran
at that peak would reach, and ``..._actor_only`` the same with a critic that cost nothing. Below 1,
no fp32 implementation of this policy and update can match SB3 on this machine.

The recurrent layers do not run near that peak: truncated BPTT multiplies a minibatch's small
(segments x hidden) state by the recurrent weights one step at a time. ``ratio_vs_sb3_lstm_kernel_only``
times PyTorch's LSTM kernel alone on the shapes PRISM ran (update minibatches forward and backward,
rollout steps forward) and gives the ratio if nothing else cost anything.
"""
from __future__ import annotations

import math
import time

import numpy as np
import torch

from prism.sim.vec_env import OBS_DIM, BatchedEnv


def _sb3_vec_env(env: BatchedEnv):
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class GymnasiumVectorToSB3(VecEnv):
        """SB3 VecEnv over any Gymnasium VectorEnv with SAME_STEP auto-reset."""

        def __init__(self, venv):
            self.venv = venv
            self.env_s = 0.0
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

        def reset(self):
            obs, _ = self.venv.reset()
            return obs

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            t0 = time.perf_counter()
            obs, rew, term, trunc, info = self.venv.step(self._actions)
            self.env_s += time.perf_counter() - t0
            done = term | trunc
            infos = [{} for _ in range(self.num_envs)]
            if "final_rows" in info:
                for j, i in enumerate(info["final_rows"]):
                    infos[i] = {"terminal_observation": info["final_obs"][j], "TimeLimit.truncated": bool(trunc[i])}
            return obs, rew, done, infos

        def close(self):
            self.venv.close()

        def get_attr(self, name, indices=None):
            return [getattr(self.venv, name)] * self.num_envs

        def set_attr(self, name, value, indices=None):
            setattr(self.venv, name, value)

        def env_method(self, name, *args, indices=None, **kwargs):
            return [getattr(self.venv, name)(*args, **kwargs)]

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * self.num_envs

        def seed(self, seed=None):
            return [None] * self.num_envs

    return GymnasiumVectorToSB3(env)


def bench_ppo(num_envs: int = 256, threads: int = 2, iterations: int = 6, rollout_len: int = 32,
              seed: int = 0, rnn_hidden: int | None = None, critic_hidden: tuple | None = None) -> dict:
    """``rnn_hidden`` (LSTM and GMM-MLP width) and ``critic_hidden`` replace the pipeline's policy
    sizes, to see what a smaller or larger policy costs; SB3's MLP is unchanged."""
    from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig
    from prism.rl.ppo import PPOConfig, PPOTrainer

    sizes: dict = {}
    if rnn_hidden is not None:
        sizes |= {"rnn_hidden": rnn_hidden, "mlp_hidden": (rnn_hidden,)}
    if critic_hidden is not None:
        sizes["critic_hidden"] = tuple(critic_hidden)
    pcfg = GMMRNNConfig(obs_dim=OBS_DIM, **sizes)

    torch.set_num_threads(threads)
    peak = matmul_peak_gflop_s(threads)  # and again after PRISM's run: on a noisy host, the best seen
    steps = num_envs * rollout_len * iterations
    cfg = PPOConfig(num_envs=num_envs, rollout_len=rollout_len, total_steps=steps, bc_coef=0.0,
                    critic_warmup_iters=0, eval_every=0, threads=threads, torch_threads=threads, seed=seed)
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        trainer = PPOTrainer(ActorCritic(pcfg), cfg, tmp, progress=False)
        t0 = time.perf_counter()
        hist = trainer.train()["history"]
        prism_s = time.perf_counter() - t0
    prism_env = sum(r["time_env_s"] for r in hist)
    prism_collect = sum(r["time_collect_s"] for r in hist)
    prism_update = sum(r["time_update_s"] for r in hist)
    actor_f, critic_f = forward_flops_per_step(trainer.model)
    actor_steps = sum(r["actor_steps_trained"] for r in hist)
    critic_samples = sum(r["critic_samples_trained"] for r in hist)
    # backward costs two forwards (input and weight gradients); rollouts run forward only
    rollout_gflop = steps * (actor_f + critic_f) / 1e9
    update_gflop = 3 * (actor_f * actor_steps + critic_f * critic_samples) / 1e9
    actor_gflop = (3 * actor_steps + steps) * actor_f / 1e9
    peak = max(peak, matmul_peak_gflop_s(threads))
    mb_segments = math.ceil(hist[0]["segments"] / cfg.minibatches)
    lstm_s = lstm_kernel_seconds(trainer.model.actor, batch=mb_segments, seq=cfg.bptt_len,
                                 backward=True) * actor_steps / (mb_segments * cfg.bptt_len)
    lstm_s += lstm_kernel_seconds(trainer.model.actor, batch=num_envs, seq=1, backward=False) * steps / num_envs

    from stable_baselines3 import PPO
    venv = _sb3_vec_env(BatchedEnv("PickToss", num_envs, seed=seed, threads=threads))
    model = PPO("MlpPolicy", venv, n_steps=rollout_len, batch_size=num_envs * rollout_len // 4, n_epochs=4,
                seed=seed, verbose=0, device="cpu")
    sb3_times = {"collect_rollouts": 0.0, "train": 0.0}

    def timed(name):  # learn() looks the phase methods up on the instance
        inner = getattr(model, name)

        def run(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                sb3_times[name] += time.perf_counter() - t
        setattr(model, name, run)

    timed("collect_rollouts")
    timed("train")
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    sb3_s = time.perf_counter() - t0
    ours, theirs = steps / prism_s, steps / sb3_s
    return {"env_steps_per_s": round(ours, 1), "sb3_env_steps_per_s": round(theirs, 1),
            "ratio_vs_sb3": round(ours / theirs, 3),
            "ratio_vs_sb3_upper_bound": round(sb3_s / prism_env, 3),
            "ratio_vs_sb3_at_matmul_peak": round(sb3_s / (prism_env + (rollout_gflop + update_gflop) / peak), 3),
            "ratio_vs_sb3_at_matmul_peak_actor_only": round(sb3_s / (prism_env + actor_gflop / peak), 3),
            "ratio_vs_sb3_lstm_kernel_only": round(sb3_s / (prism_env + lstm_s), 3),
            "prism_lstm_kernel_s": round(lstm_s, 3),
            "flops": {"prism_rollout_gflop": round(rollout_gflop, 3), "prism_update_gflop": round(update_gflop, 3),
                      "prism_actor_gflop": round(actor_gflop, 3), "matmul_peak_gflop_s": round(peak, 1),
                      "prism_achieved_gflop_s": round((rollout_gflop + update_gflop) / (prism_s - prism_env), 1),
                      # the rate PRISM's FLOPs would need to tie SB3, with env stepping as measured
                      "needed_for_ratio_1_gflop_s": round((rollout_gflop + update_gflop) / max(sb3_s - prism_env, 1e-9), 1)},
            "phases_s": {"prism": _phases(prism_s, prism_env, prism_collect, prism_update),
                         "sb3": _phases(sb3_s, venv.env_s, sb3_times["collect_rollouts"], sb3_times["train"])},
            "num_envs": num_envs, "env_steps": steps,
            "threads": threads,
            "policy": (f"GMM-LSTM {pcfg.rnn_layers}x{pcfg.rnn_hidden}, critic "
                       f"{'x'.join(map(str, pcfg.critic_hidden))} (PRISM) vs MLP 64x64 (SB3)"),
            "targets": {"env_steps_per_s": 2834, "ratio_vs_sb3": 1.0}}


def forward_flops_per_step(model) -> tuple[int, int]:
    """Matmul FLOPs of one forward step of (actor, critic): each weight matrix (LSTM input and
    recurrent weights, linear layers) multiplies one vector per step, 2 FLOPs per entry."""
    def count(m):
        return 2 * sum(p.numel() for p in m.parameters() if p.dim() == 2)
    return count(model.actor), count(model.critic)


def matmul_peak_gflop_s(threads: int, n: int = 2048, repeats: int = 5) -> float:
    """Best fp32 GFLOP/s of an n x n matmul on ``threads`` threads (large enough to run near peak)."""
    torch.set_num_threads(threads)
    a, b = torch.randn(n, n), torch.randn(n, n)
    a @ b  # warm-up
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t)
    return 2 * n ** 3 / best / 1e9


def lstm_kernel_seconds(actor, batch: int, seq: int, backward: bool, repeats: int = 7) -> float:
    """Median seconds of one call of ``actor``'s LSTM on a (batch, seq) input, with the backward pass
    (gradients of the weights) if ``backward``."""
    rnn = actor.rnn
    layers, hidden = rnn.num_layers, rnn.hidden_size
    x = torch.randn(batch, seq, rnn.input_size)
    state = (torch.randn(layers, batch, hidden) * 0.1, torch.randn(layers, batch, hidden) * 0.1)
    times = []
    for i in range(repeats + 1):
        t = time.perf_counter()
        if backward:
            out, _ = rnn(x, state)
            out.square().sum().backward()
        else:
            with torch.no_grad():
                rnn(x, state)
        if i:  # the first call warms up
            times.append(time.perf_counter() - t)
    rnn.zero_grad(set_to_none=True)
    return sorted(times)[len(times) // 2]


def _phases(total: float, env: float, collect: float, update: float) -> dict:
    return {"total": round(total, 3), "env_stepping": round(env, 3), "policy_and_storage": round(collect - env, 3),
            "update": round(update, 3), "other": round(total - collect - update, 3)}
