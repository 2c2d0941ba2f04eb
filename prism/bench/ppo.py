"""`prism bench ppo`: end-to-end refinement throughput vs PPO baselines, same env and budget, one run.

Four figures, each in env steps per second over the same number of env steps:

* PRISM's recurrent GMM-PPO (``env_steps_per_s``);
* sb3-contrib's ``RecurrentPPO`` with ``MlpLstmPolicy``, the like-for-like baseline
  (``recurrentppo_env_steps_per_s``, ``ratio_vs_recurrentppo``): its LSTM has PRISM's actor's hidden
  size and layers, its actor MLP PRISM's GMM-MLP widths, and its critic is an MLP on the observation
  (no critic LSTM) with PRISM's critic widths, behind the observation-to-LSTM-width linear layer
  RecurrentPPO puts in front of a critic without an LSTM; same rollout length, epochs and minibatch
  count. Its action head is one diagonal Gaussian where PRISM's is a Gaussian mixture, and it
  backpropagates through each rollout's whole sequences where PRISM truncates at ``bptt_len``;
* Stable-Baselines3's PPO with its default 64x64 MLP, as context (``sb3_env_steps_per_s``,
  ``ratio_vs_sb3``);
* the env alone, stepped with random actions at the same number of envs and threads, before and
  after PRISM's run, the faster of the two (``env_only_env_steps_per_s``); ``ratio_to_env_only`` is
  PRISM end to end over it, below 1 by construction since PRISM steps the same env. With
  ``processes`` > 1 PRISM trains data-parallel over that many processes (``prism.rl.data_parallel``;
  the pipeline's default is one), its time counted from when they are all up (``startup_s`` beside
  it); the env alone is then stepped both ways, in one process on every thread and in that many
  processes at once with their shares of the envs and threads, and the faster is the limit
  (``env_only_by_layout``).

Every side steps the same BatchedEnv (the SB3 ones through an adapter from the Gymnasium vector API to
SB3's VecEnv). sb3-contrib comes with the ``bench`` extra; without it the RecurrentPPO figures are
None, ``recurrentppo_missing`` says what to install, and the rest is measured as usual.

Each learner's time is also split into env stepping, the rest of collection (policy inference and
rollout storage), the update, and what is left (logging, checkpoints). Env stepping is the same work
on every side, so ``sb3 total / prism env stepping`` bounds the ratio PRISM could reach with a policy
and an update that cost nothing: ``ratio_vs_sb3_upper_bound``.

A tighter bound counts the matrix-multiply FLOPs PRISM's rollouts and updates must do (from the
weight shapes and the steps each trained on) and divides them by this machine's fp32 matmul peak,
measured in the same run: ``ratio_vs_sb3_at_matmul_peak`` is the ratio a PRISM whose every FLOP ran
at that peak would reach, and ``..._actor_only`` the same with a critic that cost nothing. Below 1,
no fp32 implementation of this policy and update can match SB3 on this machine.
``ratio_vs_recurrentppo_at_matmul_peak`` and ``ratio_to_env_only_at_matmul_peak`` are the same bound
for the like-for-like ratios.

The recurrent layers do not run near that peak: truncated BPTT multiplies a minibatch's small
(segments x hidden) state by the recurrent weights one step at a time. ``ratio_vs_sb3_lstm_kernel_only``
times PyTorch's LSTM kernel alone on the shapes PRISM ran (update minibatches forward and backward,
rollout steps forward) and gives the ratio if nothing else cost anything;
``ratio_vs_recurrentppo_lstm_kernel_only`` and ``ratio_to_env_only_lstm_kernel_only`` are the same
for the like-for-like ratios.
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


RECURRENTPPO_EXTRA = "sb3-contrib is not installed: pip install 'prism-robot[bench]' (also in the dev extra)"


def bench_ppo(num_envs: int = 256, threads: int = 2, iterations: int = 6, rollout_len: int = 32,
              seed: int = 0, rnn_hidden: int | None = None, critic_hidden: tuple | None = None,
              processes: int | None = None) -> dict:
    """``rnn_hidden`` (LSTM and GMM-MLP width) and ``critic_hidden`` replace the pipeline's policy
    sizes, to see what a smaller or larger policy costs; RecurrentPPO follows them, SB3's MLP does not.
    ``processes`` > 1 trains PRISM over that many data-parallel processes, ``threads`` split evenly."""
    from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig
    from prism.rl.config import thread_counts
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
    processes = processes or 1
    layout = {"processes": processes, **thread_counts(threads, processes)}
    cfg = PPOConfig(num_envs=num_envs, rollout_len=rollout_len, total_steps=steps, bc_coef=0.0,
                    critic_warmup_iters=0, eval_every=0, seed=seed, **layout)
    # the env alone before and after PRISM's run, the faster taken: on a host whose speed drifts, the
    # limit is the best the env showed (PRISM's own env stepping has been faster than one measurement)
    layouts = {f"1x{threads}": (1, threads)}
    if cfg.processes > 1:
        layouts[f"{cfg.processes}x{cfg.threads}"] = (cfg.processes, cfg.threads)
    env_only = {name: env_only_seconds(cfg.task, num_envs, t, steps, seed, processes=p)
                for name, (p, t) in layouts.items()}
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        trainer = PPOTrainer(ActorCritic(pcfg), cfg, tmp, progress=False)
        t0 = time.perf_counter()
        result = trainer.train()
        hist = result["history"]
        # from when every rank is up: SB3's learners are timed from learn(), after their setup
        prism_s = time.perf_counter() - t0 - result["startup_s"]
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
    env_only = {name: min(s, env_only_seconds(cfg.task, num_envs, layouts[name][1], steps, seed,
                                              processes=layouts[name][0])) for name, s in env_only.items()}
    env_only_s = min(env_only.values())
    # the LSTM kernel on one rank's shapes and threads; the ranks run theirs at the same time
    torch.set_num_threads(cfg.torch_threads)
    local_envs = num_envs // cfg.processes
    mb_segments = math.ceil(hist[0]["segments"] / cfg.minibatches)
    lstm_s = lstm_kernel_seconds(trainer.model.actor, batch=mb_segments, seq=cfg.bptt_len,
                                 backward=True) * actor_steps / (mb_segments * cfg.bptt_len) / cfg.processes
    lstm_s += lstm_kernel_seconds(trainer.model.actor, batch=local_envs, seq=1, backward=False) * (
        steps / num_envs)
    torch.set_num_threads(threads)

    # both SB3 learners: PRISM's rollout length, epochs and minibatch count (batch_size is in samples)
    sb3_kwargs = dict(n_steps=rollout_len, batch_size=num_envs * rollout_len // cfg.minibatches,
                      n_epochs=cfg.epochs, seed=seed, verbose=0, device="cpu")
    try:
        from sb3_contrib import RecurrentPPO
    except ImportError:
        rec = None
    else:
        lstm_kwargs = dict(lstm_hidden_size=pcfg.rnn_hidden, n_lstm_layers=pcfg.rnn_layers, shared_lstm=False,
                           enable_critic_lstm=False,
                           net_arch=dict(pi=list(pcfg.mlp_hidden), vf=list(pcfg.critic_hidden)))
        rec = _learn_timed(lambda venv: RecurrentPPO("MlpLstmPolicy", venv, policy_kwargs=lstm_kwargs, **sb3_kwargs),
                           cfg.task, num_envs, threads, seed, steps)
    from stable_baselines3 import PPO
    sb3 = _learn_timed(lambda venv: PPO("MlpPolicy", venv, **sb3_kwargs), cfg.task, num_envs, threads, seed, steps)
    sb3_s = sb3["total"]
    ours, theirs = steps / prism_s, steps / sb3_s
    rec_rate = steps / rec["total"] if rec else None
    env_only_rates = {name: round(steps / s, 1) for name, s in env_only.items()}
    env_only = steps / env_only_s
    phases = {"prism": _phases(prism_s, prism_env, prism_collect, prism_update)}
    if rec:
        phases["recurrentppo"] = _phases(**rec)
    phases["sb3"] = _phases(**sb3)
    out = {"env_steps_per_s": round(ours, 1),
           "recurrentppo_env_steps_per_s": round(rec_rate, 1) if rec else None,
           "ratio_vs_recurrentppo": round(ours / rec_rate, 3) if rec else None}
    if not rec:
        out["recurrentppo_missing"] = RECURRENTPPO_EXTRA
    # PRISM's time if its every FLOP ran at the matmul peak, env stepping as measured:
    # a target above its bound is out of reach for any fp32 implementation of this policy here
    at_peak_s = prism_env + (rollout_gflop + update_gflop) / peak
    lstm_only_s = prism_env + lstm_s   # PRISM if the LSTM kernel were all it cost beyond env stepping
    lstm_desc = f"LSTM {pcfg.rnn_layers}x{pcfg.rnn_hidden}"
    critic_desc = "x".join(map(str, pcfg.critic_hidden))
    return out | {
            "env_only_env_steps_per_s": round(env_only, 1),
            "ratio_to_env_only": round(ours / env_only, 3),
            "sb3_env_steps_per_s": round(theirs, 1),
            "ratio_vs_sb3": round(ours / theirs, 3),
            "ratio_vs_sb3_upper_bound": round(sb3_s / prism_env, 3),
            "ratio_vs_sb3_at_matmul_peak": round(sb3_s / at_peak_s, 3),
            "ratio_vs_sb3_at_matmul_peak_actor_only": round(sb3_s / (prism_env + actor_gflop / peak), 3),
            "ratio_vs_sb3_lstm_kernel_only": round(sb3_s / lstm_only_s, 3),
            "ratio_vs_recurrentppo_at_matmul_peak": round(rec["total"] / at_peak_s, 3) if rec else None,
            "ratio_to_env_only_at_matmul_peak": round(env_only_s / at_peak_s, 3),
            "ratio_vs_recurrentppo_lstm_kernel_only": round(rec["total"] / lstm_only_s, 3) if rec else None,
            "ratio_to_env_only_lstm_kernel_only": round(env_only_s / lstm_only_s, 3),
            "prism_lstm_kernel_s": round(lstm_s, 3),
            "flops": {"prism_rollout_gflop": round(rollout_gflop, 3), "prism_update_gflop": round(update_gflop, 3),
                      "prism_actor_gflop": round(actor_gflop, 3), "matmul_peak_gflop_s": round(peak, 1),
                      "prism_achieved_gflop_s": round((rollout_gflop + update_gflop) / (prism_s - prism_env), 1),
                      # the rate PRISM's FLOPs would need to tie SB3, with env stepping as measured
                      # None: SB3's whole run took less than PRISM's env stepping alone, so no compute speed reaches 1
                      "needed_for_ratio_1_gflop_s": round((rollout_gflop + update_gflop) / (sb3_s - prism_env), 1)
                      if sb3_s > prism_env else None},
            "phases_s": phases,
            "num_envs": num_envs, "env_steps": steps,
            "threads": threads, "processes": cfg.processes, "threads_per_process": cfg.threads,
            "startup_s": result["startup_s"],
            "env_only_by_layout": env_only_rates,   # "<processes>x<threads each>": env-steps/s
            "ppo": {"rollout_len": rollout_len, "epochs": cfg.epochs, "minibatches": cfg.minibatches,
                    "sb3_batch_size": sb3_kwargs["batch_size"],
                    # PRISM stops an iteration's epochs early past target_kl; the SB3 learners run all
                    "prism_epochs_done": [r["epochs_done"] for r in hist]},
            "policy": (f"GMM-{lstm_desc}, critic {critic_desc} (PRISM) vs {lstm_desc} + MLP "
                       f"{'x'.join(map(str, pcfg.mlp_hidden))}, critic {critic_desc} (RecurrentPPO) "
                       "vs MLP 64x64 (SB3)"),
            "targets": {"ratio_vs_recurrentppo": 2.0, "ratio_to_env_only": 0.5}}


def env_only_seconds(task: str, num_envs: int, threads: int, steps: int, seed: int = 0,
                     processes: int = 1) -> float:
    """Seconds to step a BatchedEnv of ``num_envs`` envs on ``threads`` threads for ``steps`` env
    steps in all, with uniform random actions drawn beforehand. With ``processes`` > 1, that many
    processes at once, each with ``num_envs / processes`` envs on ``threads`` threads, started
    together; the seconds are the slowest one's."""
    if processes > 1:
        return _env_only_in_processes(task, num_envs, threads, steps, seed, processes)
    return _step_randomly(task, num_envs, threads, steps, seed)


def _step_randomly(task: str, num_envs: int, threads: int, steps: int, seed: int, barrier=None) -> float:
    """The seconds of the stepping alone (after ``barrier``, when given: processes start together)."""
    env = BatchedEnv(task, num_envs, seed=seed, threads=threads)
    try:
        env.reset(seed=seed)
        n = math.ceil(steps / num_envs)
        actions = np.random.default_rng(seed).uniform(-1, 1, (n, num_envs, env.act_dim)).astype(np.float32)
        if barrier is not None:
            barrier.wait()
        t0 = time.perf_counter()
        for a in actions:
            env.step(a)
        return time.perf_counter() - t0
    finally:
        env.close()


def _env_only_worker(args: tuple, barrier, results) -> None:
    results.put(_step_randomly(*args, barrier=barrier))


def _env_only_in_processes(task: str, num_envs: int, threads: int, steps: int, seed: int,
                           processes: int) -> float:
    import multiprocessing as mp
    ctx = mp.get_context("spawn")
    barrier, results = ctx.Barrier(processes), ctx.Queue()
    n = num_envs // processes
    procs = [ctx.Process(target=_env_only_worker, args=((task, n, threads, steps // processes, seed + r),
                                                        barrier, results)) for r in range(processes)]
    for p in procs:
        p.start()
    try:
        times = [results.get(timeout=600) for _ in procs]
    finally:
        for p in procs:
            p.join(timeout=10)
            if p.is_alive():
                p.kill()
    return max(times)


def _learn_timed(make_model, task: str, num_envs: int, threads: int, seed: int, steps: int) -> dict:
    """Run ``make_model(venv).learn(steps)`` on a fresh BatchedEnv; seconds in all, in env stepping,
    in ``collect_rollouts`` and in ``train`` (keyword arguments of :func:`_phases`)."""
    venv = _sb3_vec_env(BatchedEnv(task, num_envs, seed=seed, threads=threads))
    model = make_model(venv)
    # a logger with no outputs: SB3's own default makes an empty SB3-<date> folder in the temp dir per run
    from stable_baselines3.common.logger import Logger
    model.set_logger(Logger(folder=None, output_formats=[]))
    times = {"collect_rollouts": 0.0, "train": 0.0}

    def timed(name):  # learn() looks the phase methods up on the instance
        inner = getattr(model, name)

        def run(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                times[name] += time.perf_counter() - t
        setattr(model, name, run)

    timed("collect_rollouts")
    timed("train")
    torch.set_num_threads(threads)
    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=steps)
        total = time.perf_counter() - t0
    finally:
        venv.close()
    return {"total": total, "env": venv.env_s, "collect": times["collect_rollouts"],
            "update": times["train"]}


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
