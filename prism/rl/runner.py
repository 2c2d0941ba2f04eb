"""The PPO runner: owns the batched env, collects rollouts into ``RolloutStorage``, hands them to
``prism.rl.ppo.PPO``, evaluates, logs (metrics.csv, TensorBoard, progress line) and writes the
checkpoint it resumes from exactly.

One iteration: collect ``rollout_len`` steps from every env -> ``PPO.update`` -> log -> last.pt.
With ``PPOConfig.processes`` > 1 the training is data-parallel (``prism.rl.data_parallel``): this
trainer is rank 0, and each rank steps its own share of the envs.
"""
from __future__ import annotations

import csv
import math
import time
from dataclasses import asdict
from pathlib import Path
from typing import Callable

import numpy as np
import torch

import prism
from prism.errors import PrismError, RefineError
from prism.interrupt import raise_if_interrupted
from prism.io import atomic_file
from prism.policies.gmm_rnn import ActorCritic
from prism.rl.data_parallel import Workers, rank_seed, worker_spec
from prism.rl.ppo import PPO, PPOConfig
from prism.rl.storage import RolloutStorage
from prism.sim.vec_env import BatchedEnv
from prism.worker_processes import start_server, worker_context


def make_env(cfg: PPOConfig, rank: int = 0) -> BatchedEnv:
    """Rank ``rank``'s share of the batched env of ``cfg``'s task (personalized when ``cfg.intent``
    is set) and reward terms."""
    return BatchedEnv(cfg.task_spec(), cfg.num_envs // cfg.processes, seed=rank_seed(cfg.seed, rank),
                      threads=cfg.threads, reward_terms=cfg.reward_terms,
                      stop_settled_misses=cfg.intent is not None and cfg.stop_settled_misses)


def check_layout(cfg: PPOConfig) -> None:
    """Every rank needs the same whole number of envs, and at least one segment per minibatch."""
    p = cfg.processes
    if isinstance(p, bool) or not isinstance(p, int) or p < 1:
        raise RefineError(f"processes must be a whole number >= 1, got {p!r}")
    if p > 1 and (cfg.num_envs % p or cfg.num_envs // p < cfg.minibatches):
        raise RefineError(f"num_envs={cfg.num_envs} must split evenly over processes={p} into at least "
                          f"minibatches={cfg.minibatches} envs per process")


class PPOTrainer:
    """Owns the env, the actor-critic, the PPO update (``alg``) and the rollout storage (``buf``);
    ``train()`` runs it. ``rank`` and ``group`` are set by ``prism.rl.data_parallel`` for ranks 1..,
    whose ``serve()`` follows rank 0's commands; ``train()`` starts them (its ``startup_s``)."""

    def __init__(self, model: ActorCritic, cfg: PPOConfig, out_dir: str | Path, demo_dataset=None,
                 extra_terms: list | None = None, eval_fn: Callable | None = None, progress: bool = True,
                 log_name: str = "refine", rank: int = 0, group=None):
        self.cfg, self.model, self.out = cfg, model, Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        check_layout(cfg)
        self.rank, self.group = rank, group
        if cfg.processes > 1 and rank == 0:    # the ranks' fork server loads while this rank builds its env
            start_server(worker_context())
        prism.warn_if_threads_spin()
        torch.set_num_threads(cfg.torch_threads)
        seed = rank_seed(cfg.seed, rank)
        torch.manual_seed(seed)
        self.env = make_env(cfg, rank)
        n = self.env.num_envs
        if model.config.obs_dim != self.env.obs_dim or model.config.act_dim != self.env.act_dim:
            raise RefineError(f"policy expects obs_dim={model.config.obs_dim}, act_dim={model.config.act_dim} "
                              f"but task {cfg.task} has obs_dim={self.env.obs_dim}, act_dim={self.env.act_dim}")
        self.extra_terms = list(extra_terms or [])
        for name, fn, weight, comps in self.extra_terms:
            self.env.reward_manager.add_term(name, fn, weight, has_components=comps)
        self.demos = demo_dataset
        if demo_dataset is not None and demo_dataset.obs_dim != self.env.obs_dim:
            raise RefineError(f"demo buffer has obs_dim={demo_dataset.obs_dim}, task {cfg.task} has "
                              f"{self.env.obs_dim}: it was recorded on another scene or observation layout")
        self.gen = torch.Generator().manual_seed(seed)
        self.alg = PPO(model, cfg, self.gen, demos=demo_dataset, group=group)
        pc = model.config
        self.buf = RolloutStorage(cfg.rollout_len, n, pc.obs_dim, pc.act_dim, pc.rnn_layers, pc.rnn_hidden)
        self.eval_fn = eval_fn
        self.progress = progress
        self.log_name = log_name
        self.iteration, self.env_steps = 0, 0
        self.history: list[dict] = []
        self.obs, _ = self.env.reset(seed=seed)
        self.hidden = model.actor.initial_state(n)
        self.starts = torch.ones(n)
        self.term_curves: dict[str, list[float]] = {}
        self.wall_s = 0.0
        self._start_iter = 0            # iteration this process started (or resumed) at, for the ETA
        self._rank_states: list[dict] = []   # rank 0: ranks 1..'s states at the last iteration (or checkpoint)

    # -- rollout ---------------------------------------------------------------------------
    @torch.no_grad()
    def collect(self) -> dict:
        """Fill ``buf`` with one rollout; returns the means of the episodes that ended in it (this
        rank's: in a data-parallel training rank 0 adds the others' after the update)."""
        cfg, buf = self.cfg, self.buf
        ep_stats: dict[str, list] = {}
        env_s = 0.0
        for t in range(cfg.rollout_len):
            obs_t = torch.as_tensor(self.obs)
            buf.add_observation(t, obs_t, self.hidden, self.starts)
            action, logp, self.hidden = self.alg.act(obs_t, self.hidden)
            buf.add_action(t, action, logp)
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
            buf.add_outcome(t, rew, done)
            self.hidden = self.model.actor.reset_state(self.hidden, done.bool())
            self.starts = done
            if "episode" in info:
                self._add_episodes(ep_stats, info["episode"])
        # the critic does not change during a rollout: its values of every step in one pass
        buf.values = self.model.value(buf.obs.reshape(buf.T * buf.N, -1)).reshape(buf.T, buf.N)
        buf.last_value = self.model.value(torch.as_tensor(self.obs))
        self.env_steps += cfg.steps_per_iter
        self._episodes = ep_stats
        return _episode_means(ep_stats, env_s)

    def _add_episodes(self, ep_stats: dict, ep: dict) -> None:
        for k in self.env.task.metrics:
            ep_stats.setdefault(k, []).extend(ep[k].tolist())
        for k, v in ep["reward_terms"].items():
            ep_stats.setdefault("term/" + k, []).extend(v.tolist())
        for k, v in ep["failure_modes"].items():
            ep_stats.setdefault("fail/" + k, []).extend(v.tolist())
        ep_stats.setdefault("length", []).extend(ep["length"].tolist())

    def update(self) -> dict:
        """``PPO.update`` on the collected rollout."""
        return self.alg.update(self.buf, self.iteration)

    # -- loop ------------------------------------------------------------------------------
    def train(self) -> dict:
        cfg = self.cfg
        n_iters = math.ceil(cfg.total_steps / cfg.steps_per_iter)
        csv_path = self.out / "metrics.csv"
        t_start = time.perf_counter() - self.wall_s
        t_workers = time.perf_counter()
        workers = self._start_workers() if cfg.processes > 1 and self.iteration < n_iters else None
        startup_s = time.perf_counter() - t_workers     # starting ranks 1.. (a worker process each)
        writer = _tb_writer(self.out)
        finished = False
        try:
            while self.iteration < n_iters:
                raise_if_interrupted()
                t0 = time.perf_counter()
                if workers is not None:
                    workers.command({"op": "iterate", "iteration": self.iteration})
                roll = self.collect()
                t_update = time.perf_counter()
                upd = self.update()
                if workers is not None:   # one exchange per iteration: the ranks' episodes and states
                    parts = self.group.gather_objects(None)[1:]
                    self._rank_states = [state for _, state in parts]
                    self._check_lockstep()
                    roll = _episode_means(_concat([self._episodes] + [eps for eps, _ in parts]), roll["time_env_s"])
                # where an iteration's time goes (prism bench ppo reports the sums)
                upd["time_collect_s"] = round(t_update - t0, 4)
                upd["time_update_s"] = round(time.perf_counter() - t_update, 4)
                self.iteration += 1
                row = self._row(roll, upd, n_iters)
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
                    self._print_progress(row, n_iters)
            finished = True
        except RuntimeError as exc:    # a collective failed: report the rank that exited, if one did
            err = workers.failure(exc) if workers is not None and not isinstance(exc, PrismError) else None
            if err is not None:
                raise err from exc
            raise
        finally:
            if writer is not None:
                writer.close()
            if workers is not None:
                workers.close(ok=finished)
                self.group = self.alg.group = None
        return {"iterations": self.iteration, "env_steps": self.env_steps, "wall_s": round(self.wall_s, 2),
                "startup_s": round(startup_s, 3), "history": self.history}

    def _start_workers(self) -> Workers:
        """Rank 0: start ranks 1.. and hand them the checkpoint's states when resuming."""
        workers = Workers(worker_spec(self), self.cfg.processes, self.out)
        self.group = self.alg.group = workers.group
        try:
            for r, state in enumerate(self._rank_states, start=1):
                self.group.send_object({"op": "load", "rank_state": state, "state_dict": self.model.state_dict(),
                                        "alg": self.alg.state_dict()}, r)
        except BaseException:
            workers.close(ok=False)
            self.group = self.alg.group = None
            raise
        return workers

    def serve(self) -> None:
        """Ranks 1..: iterate, load or stop as rank 0 says, sending this rank's state after each
        iteration (rank 0's checkpoint keeps it)."""
        while True:
            cmd = self.group.recv_object(0)
            if cmd["op"] == "stop":
                return
            if cmd["op"] == "load":
                self.model.load_state_dict(cmd["state_dict"])
                self.alg.load_state_dict(cmd["alg"])
                self._set_rank_state(cmd["rank_state"])
                continue
            self.iteration = cmd["iteration"]
            self.collect()
            self.update()
            self.group.gather_objects((self._episodes, self._rank_state()))

    def _row(self, roll: dict, upd: dict, n_iters: int) -> dict:
        """The iteration's log row: rollout means, update stats and (when due) the evaluation."""
        cfg = self.cfg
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
        return row

    def _print_progress(self, row: dict, n_iters: int) -> None:
        eta = (n_iters - self.iteration) * (self.wall_s / max(1, self.iteration - self._start_iter))
        ev = f" eval {100 * row['eval_success']:.1f}%" if "eval_success" in row else ""
        print(f"[{self.log_name}] iter {self.iteration}/{n_iters} steps {self.env_steps:,} "
              f"{row['env_steps_per_s']:,.0f} steps/s train-success "
              f"{100 * row['train_success']:.1f}%{ev} kl {row.get('approx_kl', 0):.3f} "
              f"ETA {eta / 60:.1f} min", flush=True)

    # -- checkpoints -----------------------------------------------------------------------
    def _check_lockstep(self) -> None:
        """Every rank stepped with the same averaged gradients, so their weights must be equal."""
        mine = weights_fingerprint(self.model)
        for r, state in enumerate(self._rank_states, start=1):
            if state["weights"] != mine:
                raise RefineError(f"data-parallel rank {r}'s weights differ from rank 0's after iteration "
                                  f"{self.iteration} (fingerprints {state['weights']} and {mine})")

    def _rank_state(self) -> dict:
        """What this rank alone holds: its env worlds, random streams and rollout position (and a
        fingerprint of its weights, which rank 0 checks)."""
        env = self.env
        # the fingerprint is for rank 0's lockstep check; one process has nothing to compare it with
        return {"weights": weights_fingerprint(self.model) if self.group is not None else None,
                "env_states": env.get_env_states(),
                "env_rng": env.rng_state, "torch_gen": self.gen.get_state(), "torch_rng": torch.get_rng_state(),
                "obs": self.obs, "hidden": self.hidden, "starts": self.starts}

    def _set_rank_state(self, p: dict) -> None:
        if len(p["env_states"]) != self.env.num_envs:
            raise RefineError(f"the checkpoint holds {len(p['env_states'])} envs for a rank of {self.env.num_envs}: "
                              "it was written with another num_envs; resume with the same, or use a new --out")
        for i, s in enumerate(p["env_states"]):
            self.env.set_env_state(i, s)
        if p["env_rng"] is not None:    # None: a rank added on resume keeps its fresh streams
            self.env.set_rng_state(p["env_rng"])
            self.gen.set_state(p["torch_gen"])
            torch.set_rng_state(p["torch_rng"])
        self.obs, self.hidden, self.starts = p["obs"], p["hidden"], p["starts"]

    def save(self, path: Path) -> None:
        """Everything needed to continue exactly: weights, optimizers, env worlds, RNGs, hidden state
        (rank 0's at the top level, ranks 1..'s under ``ranks``)."""
        payload = {
            "format": "prism-ppo", "format_version": 1, "config": asdict(self.cfg),
            "policy_config": self.model.config.to_dict(), "state_dict": self.model.state_dict(),
            **self.alg.state_dict(),                          # actor_opt, critic_opt, np_rng
            "iteration": self.iteration, "env_steps": self.env_steps, "wall_s": self.wall_s,
            "history": self.history, "term_curves": self.term_curves,
            **self._rank_state(), "ranks": self._rank_states,
        }
        with atomic_file(path, "wb") as f:
            torch.save(payload, f)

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
        self.alg.load_state_dict(p)
        self.iteration, self.env_steps, self.wall_s = p["iteration"], p["env_steps"], p["wall_s"]
        self.history, self.term_curves = p["history"], p.get("term_curves", {})
        states = [p] + p.get("ranks", [])
        if len(states) != self.cfg.processes:
            states = reshard(states, self.cfg.processes, path)
        self._set_rank_state(states[0])
        self._rank_states = states[1:]
        self._start_iter = self.iteration
        # metrics.csv: drop rows past the checkpoint (an iteration killed after logging)
        _truncate_csv(self.out / "metrics.csv", self.iteration)


def _episode_means(ep_stats: dict, env_s: float) -> dict:
    return ({k: float(np.mean(v)) for k, v in ep_stats.items()}
            | {"episodes": len(ep_stats.get("length", [])), "time_env_s": round(env_s, 4)})


def _concat(parts: list[dict]) -> dict:
    """Episode lists of several ranks, key by key in rank order."""
    keys = dict.fromkeys(k for part in parts for k in part)
    return {k: [x for part in parts for x in part.get(k, [])] for k in keys}


def weights_fingerprint(model: torch.nn.Module) -> tuple[float, float]:
    """Two sums that equal weights give bit for bit (and different weights almost never do)."""
    with torch.no_grad():
        flat = torch.cat([p.reshape(-1) for p in model.parameters()]).double()
        return float(flat.sum()), float((flat * torch.arange(1, flat.numel() + 1, dtype=torch.float64)).sum())


def reshard(states: list[dict], processes: int, path: Path) -> list[dict]:
    """Rank states of a checkpoint written over another number of processes (``--threads`` changed
    on resume), redealt: the envs' worlds, observations and LSTM states are cut into ``processes``
    equal shares in env order; a rank keeps its saved random streams when it had some, a new rank
    starts fresh ones. The training goes on from the same worlds, not bit for bit as it would have."""
    cat = lambda k, axis=0: np.concatenate([np.asarray(s[k]) for s in states], axis)   # noqa: E731
    env_states, obs, starts = cat("env_states"), cat("obs"), torch.cat([s["starts"] for s in states])
    h = torch.cat([s["hidden"][0] for s in states], 1)
    c = torch.cat([s["hidden"][1] for s in states], 1)
    n = len(env_states)
    if n % processes:
        raise RefineError(f"{path} holds {n} envs, which do not split over processes={processes}")
    k = n // processes
    out = []
    for r in range(processes):
        sl = slice(r * k, (r + 1) * k)
        old = states[r] if r < len(states) else {}
        out.append({"env_states": env_states[sl], "obs": obs[sl], "starts": starts[sl],
                    "hidden": (h[:, sl].contiguous(), c[:, sl].contiguous()),
                    **{key: old.get(key) for key in ("env_rng", "torch_gen", "torch_rng")}})
    return out


# ------------------------------------------------------------------ logs
def _tb_writer(out: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
        return SummaryWriter(str(out / "tb"))
    except Exception:  # tensorboard missing: CSV still has everything
        return None


def _append_csv(path: Path, row: dict) -> None:
    """Append ``row``'s scalar fields; a field the header lacks rewrites the file with the header
    widened (earlier rows get empty cells there)."""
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
    """Keep the rows up to ``last_iteration``."""
    if not path.exists():
        return
    rows = list(csv.DictReader(open(path)))
    keep = [r for r in rows if int(float(r["iteration"])) <= last_iteration]
    if len(keep) != len(rows) and rows:
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, list(rows[0].keys()))
            w.writeheader()
            w.writerows(keep)
