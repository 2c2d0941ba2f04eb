"""PPO for the recurrent GMM policy, with the behavior-cloning regularizer of the paper's Eq. 2:

    L_RL(theta) = E[L_PPO(theta)] - gamma * E_{(o, a) ~ D*}[log pi_theta(a | o)]

Read it top to bottom: config, the pure functions (GAE, clipped objective), rollout storage, the
trainer (collect -> advantages -> update -> log/checkpoint). The refined policy is the imitation
network itself (weights loaded) with an MLP critic attached, so the prior is preserved.

Recurrence: rollouts store the LSTM state at every step; the update cuts the rollout into chunks of
``bptt_len`` steps, splits chunks at episode starts into padded segments, and replays each segment
from its stored initial state in one LSTM call (truncated back-propagation through time).
"""
from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from prism.errors import RefineError
from prism.interrupt import raise_if_interrupted
from prism.policies.gmm_rnn import ActorCritic, GMMParams
from prism.sim.vec_env import BatchedEnv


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
    threads: int = 2
    torch_threads: int = 2
    # a personalized task: the prism.intent.Intent (as a dict) whose success the task measures
    intent: dict | None = None

    def task_spec(self):
        """The TaskSpec trained on: the intent's personalized task when given, else ``task``."""
        from prism.intent.task import resolve_task
        return resolve_task(self.task, self.intent)

    @property
    def steps_per_iter(self) -> int:
        return self.num_envs * self.rollout_len


# ------------------------------------------------------------------ pure functions (tested alone)
def compute_gae(rewards: torch.Tensor, values: torch.Tensor, dones: torch.Tensor, last_value: torch.Tensor,
                gamma: float, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
    """rewards/values/dones (T, N); dones[t] = episode ended at step t (no bootstrap past it).
    Returns (advantages, returns), each (T, N)."""
    T = rewards.shape[0]
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(last_value)
    for t in reversed(range(T)):
        next_v = last_value if t == T - 1 else values[t + 1]
        nonterminal = 1.0 - dones[t]
        delta = rewards[t] + gamma * next_v * nonterminal - values[t]
        last = delta + gamma * lam * nonterminal * last
        adv[t] = last
    return adv, adv + values


def clipped_surrogate(new_logp: torch.Tensor, old_logp: torch.Tensor, adv: torch.Tensor, clip: float
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """PPO's clipped objective as a loss to minimise. Returns (loss, approx_kl, clip_fraction)."""
    log_ratio = new_logp - old_logp
    ratio = log_ratio.exp()
    loss = -torch.min(ratio * adv, ratio.clamp(1 - clip, 1 + clip) * adv).mean()
    with torch.no_grad():
        approx_kl = ((ratio - 1) - log_ratio).mean()
        clip_frac = ((ratio - 1).abs() > clip).float().mean()
    return loss, approx_kl, clip_frac


# ------------------------------------------------------------------ storage
class RolloutStorage:
    def __init__(self, T: int, N: int, obs_dim: int, act_dim: int, layers: int, hidden: int):
        self.obs = torch.zeros(T, N, obs_dim)
        self.actions = torch.zeros(T, N, act_dim)
        self.logp = torch.zeros(T, N)
        self.rewards = torch.zeros(T, N)
        self.dones = torch.zeros(T, N)
        self.starts = torch.zeros(T, N)        # 1 where step t is the first of an episode
        self.values = torch.zeros(T, N)
        self.h = torch.zeros(T, layers, N, hidden)
        self.c = torch.zeros(T, layers, N, hidden)


# ------------------------------------------------------------------ trainer
class PPOTrainer:
    """Owns the env, the actor-critic, the optimizers and the demo buffer; ``train()`` runs it."""

    def __init__(self, model: ActorCritic, cfg: PPOConfig, out_dir: str | Path, demo_dataset=None,
                 extra_terms: list | None = None, eval_fn: Callable | None = None, progress: bool = True,
                 log_name: str = "refine"):
        self.cfg, self.model, self.out = cfg, model, Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(cfg.torch_threads)
        torch.manual_seed(cfg.seed)
        self.env = BatchedEnv(cfg.task_spec(), cfg.num_envs, seed=cfg.seed, threads=cfg.threads,
                              reward_terms=cfg.reward_terms)
        if model.config.obs_dim != self.env.obs_dim or model.config.act_dim != self.env.act_dim:
            raise RefineError(f"policy expects obs_dim={model.config.obs_dim}, act_dim={model.config.act_dim} "
                              f"but task {cfg.task} has obs_dim={self.env.obs_dim}, act_dim={self.env.act_dim}")
        for name, fn, weight, comps in (extra_terms or []):
            self.env.reward_manager.add_term(name, fn, weight, has_components=comps)
        self.demos = demo_dataset
        if cfg.bc_coef > 0 and demo_dataset is None:
            raise RefineError("bc_coef > 0 needs a demo buffer (the demonstration dataset)")
        if demo_dataset is not None and demo_dataset.obs_dim != self.env.obs_dim:
            raise RefineError(f"demo buffer has obs_dim={demo_dataset.obs_dim}, task {cfg.task} has "
                              f"{self.env.obs_dim}: it was recorded on another scene or observation layout")
        model.actor.set_std_bounds(cfg.std_min, cfg.std_max)
        self.actor_opt = torch.optim.Adam(model.actor.parameters(), lr=cfg.actor_lr, eps=1e-5)
        self.critic_opt = torch.optim.Adam(model.critic.parameters(), lr=cfg.critic_lr, eps=1e-5)
        pc = model.config
        self.buf = RolloutStorage(cfg.rollout_len, cfg.num_envs, pc.obs_dim, pc.act_dim, pc.rnn_layers, pc.rnn_hidden)
        self.gen = torch.Generator().manual_seed(cfg.seed)
        self.np_rng = np.random.default_rng(cfg.seed + 1)
        self.eval_fn = eval_fn
        self.progress = progress
        self.log_name = log_name
        self.iteration, self.env_steps = 0, 0
        self.history: list[dict] = []
        self.obs, _ = self.env.reset(seed=cfg.seed)
        self.hidden = model.actor.initial_state(cfg.num_envs)
        self.starts = torch.ones(cfg.num_envs)
        self.term_curves: dict[str, list[float]] = {}
        self.wall_s = 0.0

    # -- rollout ---------------------------------------------------------------------------
    @torch.no_grad()
    def collect(self) -> dict:
        cfg, buf, actor = self.cfg, self.buf, self.model.actor
        ep_stats: dict[str, list] = {}
        env_s = 0.0
        for t in range(cfg.rollout_len):
            obs_t = torch.as_tensor(self.obs)
            buf.obs[t], buf.h[t], buf.c[t], buf.starts[t] = obs_t, self.hidden[0], self.hidden[1], self.starts
            action, logp, self.hidden = actor.step(obs_t, self.hidden, mode="stochastic", generator=self.gen)
            buf.actions[t], buf.logp[t] = action, logp
            buf.values[t] = self.model.value(obs_t)
            t_env = time.perf_counter()
            self.obs, rew, term, trunc, info = self.env.step(action.numpy().astype(np.float64))
            env_s += time.perf_counter() - t_env
            rew = torch.as_tensor(rew, dtype=torch.float32)
            done = torch.as_tensor(term | trunc, dtype=torch.float32)
            if trunc.any():  # time limit is not failure: bootstrap from the final observation's value
                rows = info["final_rows"]
                tr_mask = trunc[rows]
                fin_v = self.model.value(torch.as_tensor(info["final_obs"][tr_mask]))
                rew[torch.as_tensor(rows[tr_mask])] += cfg.gamma * fin_v
            buf.rewards[t], buf.dones[t] = rew, done
            self.hidden = actor.reset_state(self.hidden, done.bool())
            self.starts = done
            if "episode" in info:
                ep = info["episode"]
                for k in self.env.task.metrics:
                    ep_stats.setdefault(k, []).extend(ep[k].tolist())
                for k, v in ep["reward_terms"].items():
                    ep_stats.setdefault("term/" + k, []).extend(v.tolist())
                for k, v in ep["failure_modes"].items():
                    ep_stats.setdefault("fail/" + k, []).extend(v.tolist())
                ep_stats.setdefault("length", []).extend(ep["length"].tolist())
        self.last_value = self.model.value(torch.as_tensor(self.obs))
        self.env_steps += cfg.steps_per_iter
        return ({k: float(np.mean(v)) for k, v in ep_stats.items()}
                | {"episodes": len(ep_stats.get("length", [])), "time_env_s": round(env_s, 4)})

    # -- update ----------------------------------------------------------------------------
    def _segments(self, tensors: dict, starts: torch.Tensor, L: int):
        """Cut (S, L) chunks at episode starts into padded segments, so one LSTM call replays a
        minibatch: a segment never crosses an episode boundary and starts from its stored state."""
        S = starts.shape[0]
        st = starts.clone()
        st[:, 0] = 1.0
        seg_s, seg_a = torch.nonzero(st, as_tuple=True)            # segment starts, row-major order
        nxt = torch.full_like(seg_a, L)
        same = seg_s[1:] == seg_s[:-1]
        nxt[:-1][same] = seg_a[1:][same]
        length = nxt - seg_a
        j = torch.arange(L)
        t_idx = seg_a[:, None] + j[None, :]
        mask = j[None, :] < length[:, None]
        t_idx = torch.where(mask, t_idx, seg_a[:, None])            # padding repeats a valid step
        out = {k: v[seg_s[:, None], t_idx] for k, v in tensors.items()}
        out["mask"] = mask.float()
        out["seg"] = (seg_s, seg_a)
        return out

    def update(self) -> dict:
        cfg, buf = self.cfg, self.buf
        T, N, L = cfg.rollout_len, cfg.num_envs, cfg.bptt_len
        adv, ret = compute_gae(buf.rewards, buf.values, buf.dones, self.last_value, cfg.gamma, cfg.gae_lambda)
        if not torch.isfinite(adv).all():
            raise RefineError(f"non-finite advantages at iteration {self.iteration}")
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        n_chunks = T // L

        def chunk(x):  # (T, N, ...) -> (n_chunks * N, L, ...)
            x = x[:n_chunks * L].reshape(n_chunks, L, N, *x.shape[2:])
            return x.transpose(1, 2).reshape(n_chunks * N, L, *x.shape[3:])

        hc = chunk(buf.h.permute(0, 2, 1, 3))      # (S, L, layers, H)
        cc = chunk(buf.c.permute(0, 2, 1, 3))
        seg = self._segments({"obs": chunk(buf.obs), "act": chunk(buf.actions), "logp": chunk(buf.logp),
                              "adv": chunk(adv), "ret": chunk(ret)}, chunk(buf.starts), L)
        s_idx, a_idx = seg["seg"]
        h0 = hc[s_idx, a_idx].permute(1, 0, 2).contiguous()   # (layers, R, H)
        c0 = cc[s_idx, a_idx].permute(1, 0, 2).contiguous()
        n_seg = seg["mask"].shape[0]
        # critic: plain MLP on observations, trained on every real step
        flat_obs, flat_ret = buf.obs.reshape(T * N, -1), ret.reshape(T * N)
        actor_frozen = self.iteration < cfg.critic_warmup_iters
        bc_coef = cfg.bc_coef * (cfg.bc_decay ** self.iteration)
        stats: dict[str, list] = {}
        trained = {"critic_samples_trained": 0, "actor_steps_trained": 0}   # for the bench's FLOP count
        stop = False
        epoch = 0
        for epoch in range(cfg.epochs):
            perm_v = torch.randperm(T * N, generator=self.gen)
            mbv = max(1, (T * N) // cfg.minibatches)
            for start in range(0, T * N, mbv):
                idx = perm_v[start:start + mbv]
                v_loss = 0.5 * (self.model.value(flat_obs[idx]) - flat_ret[idx]).pow(2).mean()
                self.critic_opt.zero_grad()
                (cfg.value_coef * v_loss).backward()
                torch.nn.utils.clip_grad_norm_(self.model.critic.parameters(), cfg.max_grad_norm)
                self.critic_opt.step()
                trained["critic_samples_trained"] += len(idx)
                stats.setdefault("value_loss", []).append(v_loss.item())
            if actor_frozen:
                continue
            perm = torch.randperm(n_seg, generator=self.gen)
            mb = max(1, n_seg // cfg.minibatches)
            for start in range(0, n_seg, mb):
                idx = perm[start:start + mb]
                params, _ = self.model.actor(seg["obs"][idx], (h0[:, idx], c0[:, idx]))
                new_logp = self.model.actor.log_prob(params, seg["act"][idx])
                m = seg["mask"][idx] > 0
                pg_loss, kl, cf = clipped_surrogate(new_logp[m], seg["logp"][idx][m], seg["adv"][idx][m], cfg.clip)
                loss = pg_loss
                if bc_coef > 0:
                    bc_nll = self._bc_nll()
                    loss = loss + bc_coef * bc_nll
                    stats.setdefault("bc_nll", []).append(bc_nll.item())
                if not torch.isfinite(loss):
                    raise RefineError(f"non-finite loss at iteration {self.iteration} (pg={pg_loss.item()})")
                self.actor_opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(self.model.actor.parameters(), cfg.max_grad_norm)
                self.actor_opt.step()
                trained["actor_steps_trained"] += len(idx) * L
                stats.setdefault("pg_loss", []).append(pg_loss.item())
                stats.setdefault("approx_kl", []).append(kl.item())
                stats.setdefault("clip_frac", []).append(cf.item())
                if cfg.target_kl and kl.item() > cfg.target_kl:
                    stop = True
                    break
            if stop:
                break
        out = {k: float(np.mean(v)) for k, v in stats.items()} | trained
        out["epochs_done"] = epoch + 1
        out["bc_coef"] = bc_coef
        out["segments"] = n_seg
        return out

    def _bc_nll(self) -> torch.Tensor:
        """Negative log-likelihood of demo action sequences (D*), fresh hidden state per sequence."""
        from prism.il.train import masked_nll
        idx = self.np_rng.integers(0, len(self.demos), self.cfg.bc_batch)
        return masked_nll(self.model.actor, self.demos.get_batch(idx))

    # -- loop ------------------------------------------------------------------------------
    def train(self) -> dict:
        cfg = self.cfg
        n_iters = math.ceil(cfg.total_steps / cfg.steps_per_iter)
        csv_path = self.out / "metrics.csv"
        writer = _tb_writer(self.out)
        t_start = time.perf_counter() - self.wall_s
        try:
            while self.iteration < n_iters:
                raise_if_interrupted()
                t0 = time.perf_counter()
                roll = self.collect()
                t_update = time.perf_counter()
                upd = self.update()
                # where an iteration's time goes (prism bench ppo reports the sums)
                upd["time_collect_s"] = round(t_update - t0, 4)
                upd["time_update_s"] = round(time.perf_counter() - t_update, 4)
                self.iteration += 1
                row = {"iteration": self.iteration, "env_steps": self.env_steps,
                       "train_success": roll.get("success", float("nan")), "episodes": roll["episodes"]}
                row |= {k: v for k, v in roll.items() if k not in ("success", "episodes")}
                row |= upd
                for k, v in roll.items():
                    if k.startswith("term/"):
                        self.term_curves.setdefault(k[5:], []).append(v)
                if self.eval_fn is not None and cfg.eval_every and (
                        self.iteration % cfg.eval_every == 0 or self.iteration == n_iters):
                    ev = self.eval_fn(self.model.actor)
                    row["eval_success"] = ev["success_rate"]
                    for k, v in ev.get("metrics", {}).items():
                        row[f"eval_{k}"] = v
                self.wall_s = time.perf_counter() - t_start
                row["wall_s"] = round(self.wall_s, 2)
                row["env_steps_per_s"] = round(cfg.steps_per_iter / (time.perf_counter() - t0), 1)
                self.history.append(row)
                _append_csv(csv_path, row)
                if writer is not None:
                    for k, v in row.items():
                        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
                            writer.add_scalar(f"{self.log_name}/{k}", v, self.env_steps)
                self.save(self.out / "last.pt")
                if self.progress:
                    eta = (n_iters - self.iteration) * (self.wall_s / max(1, self.iteration - self._start_iter))
                    ev = f" eval {100 * row['eval_success']:.1f}%" if "eval_success" in row else ""
                    print(f"[{self.log_name}] iter {self.iteration}/{n_iters} steps {self.env_steps:,} "
                          f"{row['env_steps_per_s']:,.0f} steps/s train-success "
                          f"{100 * row['train_success']:.1f}%{ev} kl {upd.get('approx_kl', 0):.3f} "
                          f"ETA {eta / 60:.1f} min", flush=True)
        finally:
            if writer is not None:
                writer.close()
        return {"iterations": self.iteration, "env_steps": self.env_steps, "wall_s": round(self.wall_s, 2),
                "history": self.history}

    _start_iter = 0

    # -- checkpoints -----------------------------------------------------------------------
    def save(self, path: Path) -> None:
        """Everything needed to continue exactly: weights, optimizers, env worlds, RNGs, hidden state."""
        env = self.env
        payload = {
            "format": "prism-ppo", "format_version": 1, "config": asdict(self.cfg),
            "policy_config": self.model.config.to_dict(), "state_dict": self.model.state_dict(),
            "actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
            "iteration": self.iteration, "env_steps": self.env_steps, "wall_s": self.wall_s,
            "history": self.history, "term_curves": self.term_curves,
            "env_states": np.stack([env.get_env_state(i) for i in range(env.num_envs)]),
            "env_rng": env._rng.bit_generator.state, "np_rng": self.np_rng.bit_generator.state,
            "torch_gen": self.gen.get_state(), "torch_rng": torch.get_rng_state(),
            "obs": self.obs, "hidden": self.hidden, "starts": self.starts,
        }
        tmp = path.with_suffix(".tmp")
        torch.save(payload, tmp)
        os.replace(tmp, path)

    def load(self, path: Path) -> None:
        try:
            p = torch.load(path, weights_only=False)
        except Exception as exc:
            raise RefineError(f"cannot read refinement checkpoint {path}: {exc}") from exc
        if p.get("format") != "prism-ppo":
            raise RefineError(f"{path} is not a PRISM refinement checkpoint (format={p.get('format')!r})")
        widths = {len(s) for s in p["env_states"]}
        if widths != {self.env.nenv_state}:
            raise RefineError(f"{path} was written by an older PRISM version (env states of {sorted(widths)} values, "
                              f"this version stores {self.env.nenv_state}): it cannot be resumed exactly; remove "
                              "it to restart this stage, or use a new --out")
        self.model.load_state_dict(p["state_dict"])
        self.actor_opt.load_state_dict(p["actor_opt"])
        self.critic_opt.load_state_dict(p["critic_opt"])
        self.iteration, self.env_steps, self.wall_s = p["iteration"], p["env_steps"], p["wall_s"]
        self.history, self.term_curves = p["history"], p.get("term_curves", {})
        for i, s in enumerate(p["env_states"]):
            self.env.set_env_state(i, s)
        self.env._rng.bit_generator.state = p["env_rng"]
        self.np_rng.bit_generator.state = p["np_rng"]
        self.gen.set_state(p["torch_gen"])
        torch.set_rng_state(p["torch_rng"])
        self.obs, self.hidden, self.starts = p["obs"], p["hidden"], p["starts"]
        self._start_iter = self.iteration
        # metrics.csv: drop rows past the checkpoint (an iteration killed after logging)
        _truncate_csv(self.out / "metrics.csv", self.iteration)


def _tb_writer(out: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
        return SummaryWriter(str(out / "tb"))
    except Exception:  # tensorboard missing: CSV still has everything
        return None


def _append_csv(path: Path, row: dict) -> None:
    flat = {k: v for k, v in row.items() if not isinstance(v, (dict, list))}
    exists = path.exists()
    if exists:
        with open(path) as f:
            header = f.readline().strip().split(",")
        if set(flat) - set(header):
            rows = list(csv.DictReader(open(path)))
            header = header + [k for k in flat if k not in header]
            with open(path, "w", newline="") as f:
                w = csv.DictWriter(f, header)
                w.writeheader()
                w.writerows(rows)
    else:
        header = list(flat)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, header)
        if not exists:
            w.writeheader()
        w.writerow(flat)


def _truncate_csv(path: Path, last_iteration: int) -> None:
    if not path.exists():
        return
    rows = list(csv.DictReader(open(path)))
    keep = [r for r in rows if int(float(r["iteration"])) <= last_iteration]
    if len(keep) != len(rows) and rows:
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, list(rows[0].keys()))
            w.writeheader()
            w.writerows(keep)
