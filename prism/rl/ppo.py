"""PPO for the recurrent GMM policy, with the behavior-cloning regularizer of the paper's Eq. 2:

    L_RL(theta) = E[L_PPO(theta)] - gamma * E_{(o, a) ~ D*}[log pi_theta(a | o)]

This module is the algorithm: ``PPOConfig``, the clipped objective, and ``PPO`` (acting during
rollouts, and ``update(storage, iteration)``: critic regression, clipped surrogate, BC term, KL early
stop, both optimizers). In a data-parallel training (``PPOConfig.processes`` > 1) ``group`` is set:
each rank's update sees its own share of the rollout, and the gradients, KL and losses of every
minibatch are averaged over the ranks before the step, so the ranks stay in lockstep. Rollout
storage, GAE and segment views are in ``prism.rl.storage``; the runner that owns the env, collects
rollouts, logs and checkpoints is ``prism.rl.runner.PPOTrainer`` (importable from here too). The
refined policy is the imitation network itself (weights loaded) with an MLP critic attached, so the
prior is preserved.
"""
from __future__ import annotations



import numpy as np
import torch

from prism.errors import RefineError
from prism.rl.config import PPOConfig
from prism.policies.gmm_rnn import ActorCritic
from prism.rl.storage import RolloutStorage, compute_gae

__all__ = ["PPOConfig", "PPO", "PPOTrainer", "RefineError", "RolloutStorage", "clipped_surrogate", "compute_gae"]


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


class PPO:
    """The update rule for an ``ActorCritic``: its two optimizers, the demo buffer of the BC term and
    the random streams it draws from (``generator`` for actions and minibatch orders, ``np_rng`` for
    demo batches). ``generator`` is shared with whoever owns the rollout loop."""

    def __init__(self, model: ActorCritic, cfg: PPOConfig, generator: torch.Generator, demos=None, group=None):
        if cfg.bc_coef > 0 and demos is None:
            raise RefineError("bc_coef > 0 needs a demo buffer (the demonstration dataset)")
        self.model, self.cfg, self.gen, self.demos = model, cfg, generator, demos
        self.group = group          # prism.rl.data_parallel.Group, or None in one process
        model.actor.set_std_bounds(cfg.std_min, cfg.std_max)
        # foreach: the same arithmetic as the per-tensor loop (bit for bit), in fewer, larger ops
        self.actor_opt = torch.optim.Adam(model.actor.parameters(), lr=cfg.actor_lr, eps=1e-5, foreach=True)
        self.critic_opt = torch.optim.Adam(model.critic.parameters(), lr=cfg.critic_lr, eps=1e-5, foreach=True)
        self.np_rng = np.random.default_rng(cfg.seed + 1)

    @torch.no_grad()
    def act(self, obs: torch.Tensor, hidden):
        """Sample actions for a batch of observations: (action, log_prob, next hidden). The critic's
        values are not needed until the rollout ends: the runner takes them in one batched pass."""
        return self.model.actor.step(obs, hidden, mode="stochastic", generator=self.gen)

    def update(self, storage: RolloutStorage, iteration: int) -> dict:
        """``cfg.epochs`` epochs over one rollout: each epoch regresses the critic on every step, then
        (past ``critic_warmup_iters``) steps the actor on recurrent segments with the clipped
        surrogate plus the BC term, stopping the update once approx KL passes ``target_kl``.
        Returns the epoch means of the losses and what was trained."""
        cfg = self.cfg
        adv, ret = storage.advantages(cfg.gamma, cfg.gae_lambda)
        if not torch.isfinite(adv).all():
            raise RefineError(f"non-finite advantages at iteration {iteration}")
        adv = (adv - adv.mean()) / (adv.std() + 1e-8) if self.group is None else self._normalized_over_ranks(adv)
        seg = storage.actor_segments(adv, ret, cfg.bptt_len)
        n_seg = seg["mask"].shape[0]
        # critic: plain MLP on observations, trained on every real step
        flat_obs, flat_ret = storage.critic_batch(ret)
        actor_frozen = iteration < cfg.critic_warmup_iters
        bc_coef = cfg.bc_coef * (cfg.bc_decay ** iteration)
        stats: dict[str, list] = {}
        trained = {"critic_samples_trained": 0, "actor_steps_trained": 0}   # for the bench's FLOP count
        epoch = 0
        for epoch in range(cfg.epochs):
            self._critic_epoch(storage, flat_obs, flat_ret, stats, trained)
            if actor_frozen:
                continue
            if self._actor_epoch(storage, seg, n_seg, bc_coef, iteration, stats, trained):
                break
        if self.group is not None:   # the whole rollout's counts
            counts = self.group.allreduce_sum_(torch.tensor(list(trained.values()), dtype=torch.float64))
            trained = {k: int(v) for k, v in zip(trained, counts.tolist())}
        out = {k: float(np.mean(v)) for k, v in stats.items()} | trained
        out["epochs_done"] = epoch + 1
        out["bc_coef"] = bc_coef
        out["segments"] = n_seg
        return out

    def _normalized_over_ranks(self, adv: torch.Tensor) -> torch.Tensor:
        """``adv`` standardised with the mean and (unbiased) std of every rank's advantages."""
        a = adv.double()
        s = self.group.allreduce_sum_(torch.stack([a.sum(), (a * a).sum(), torch.tensor(float(a.numel()))]))
        n = s[2]
        mean = s[0] / n
        std = ((s[1] - n * mean * mean) / (n - 1)).clamp_min(0).sqrt()
        return ((a - mean) / (std + 1e-8)).float()

    def _step(self, opt, params, loss: torch.Tensor | None, averaged: list[float]) -> list[float]:
        """Backward (none when ``loss`` is None), average over the ranks (gradients and ``averaged``),
        clip, step. Returns the means of ``averaged`` (its own values in one process)."""
        opt.zero_grad()
        if loss is not None:
            loss.backward()
        if self.group is not None:
            averaged = self.group.average_gradients(params, averaged)
        torch.nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm)
        opt.step()
        return averaged

    def _critic_epoch(self, storage: RolloutStorage, flat_obs, flat_ret, stats: dict, trained: dict) -> None:
        cfg = self.cfg
        for idx in storage.minibatches(flat_obs.shape[0], cfg.minibatches, self.gen, equal=self.group is not None):
            v_loss = 0.5 * (self.model.value(flat_obs[idx]) - flat_ret[idx]).pow(2).mean()
            (v_mean,) = self._step(self.critic_opt, list(self.model.critic.parameters()), cfg.value_coef * v_loss,
                                   [v_loss.item()])
            trained["critic_samples_trained"] += len(idx)
            stats.setdefault("value_loss", []).append(v_mean)

    def _actor_epoch(self, storage: RolloutStorage, seg: dict, n_seg: int, bc_coef: float, iteration: int,
                     stats: dict, trained: dict) -> bool:
        """One pass over the segments; True when approx KL passed ``target_kl`` (stop the update)."""
        cfg, actor = self.cfg, self.model.actor
        for idx in storage.minibatches(n_seg, cfg.minibatches, self.gen, equal=self.group is not None):
            new_logp, old_logp, adv, steps_run = self._segment_log_probs(seg, idx)
            pg_loss, kl, cf = clipped_surrogate(new_logp, old_logp, adv, cfg.clip)
            loss = pg_loss
            bc_nll = self.bc_nll() if bc_coef > 0 else torch.zeros(())
            loss = loss + bc_coef * bc_nll
            bad = not torch.isfinite(loss)
            if bad and self.group is None:
                raise RefineError(f"non-finite loss at iteration {iteration} (pg={pg_loss.item()})")
            # a rank with a non-finite loss contributes no gradient; every rank then stops on the flag
            pg, kl, cf, bc, n_bad = self._step(self.actor_opt, list(actor.parameters()),
                                               None if bad else loss,
                                               [pg_loss.item(), kl.item(), cf.item(), bc_nll.item(), float(bad)])
            if n_bad:
                raise RefineError(f"non-finite loss at iteration {iteration} on {round(n_bad * self.group.world)} "
                                  f"of {self.group.world} data-parallel ranks (this rank's pg={pg_loss.item()})")
            trained["actor_steps_trained"] += steps_run
            stats.setdefault("pg_loss", []).append(pg)
            stats.setdefault("approx_kl", []).append(kl)
            stats.setdefault("clip_frac", []).append(cf)
            if bc_coef > 0:
                stats.setdefault("bc_nll", []).append(bc)
            if cfg.target_kl and kl > cfg.target_kl:
                return True
        return False

    def _segment_log_probs(self, seg: dict, idx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, int]:
        """(new log-prob, rollout log-prob, advantage) of every real step of the segments ``idx``,
        and the steps the LSTM ran, padding included.

        A chunk cut at an episode start leaves two segments that share its ``bptt_len`` steps; with
        37-step episodes (a refined PickToss policy) every segment padded to ``bptt_len`` would run
        the LSTM and the head on 45 % more steps than are real. So the segments of at most half
        that length run as one batch cut to its longest and the others as another: the same
        per-step computation on 20 % more steps than are real (docs/results.md)."""
        lengths = seg["length"][idx]
        short = lengths <= seg["mask"].shape[1] // 2
        groups = [short, ~short] if short.any() and not short.all() else [torch.ones_like(short)]
        actor = self.model.actor
        new, old, adv, steps_run = [], [], [], 0
        for group in groups:
            rows, steps = idx[group], int(lengths[group].max())
            steps_run += len(rows) * steps
            params, _ = actor(seg["obs"][rows, :steps], (seg["h0"][:, rows], seg["c0"][:, rows]))
            m = seg["mask"][rows, :steps] > 0
            new.append(actor.log_prob(params, seg["act"][rows, :steps])[m])
            old.append(seg["logp"][rows, :steps][m])
            adv.append(seg["adv"][rows, :steps][m])
        return torch.cat(new), torch.cat(old), torch.cat(adv), steps_run

    def bc_nll(self) -> torch.Tensor:
        """Negative log-likelihood of demo action sequences (D*), fresh hidden state per sequence."""
        from prism.il.train import masked_nll
        idx = self.np_rng.integers(0, len(self.demos), self.cfg.bc_batch)
        if self.group is not None:   # every rank draws the same windows and takes its share
            idx = idx[self.group.rank::self.group.world]
        return masked_nll(self.model.actor, self.demos.get_batch(idx))

    # -- checkpoint parts ------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Optimizer states and the demo-batch stream (``generator`` belongs to the runner)."""
        return {"actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
                "np_rng": self.np_rng.bit_generator.state}

    def load_state_dict(self, state: dict) -> None:
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.np_rng.bit_generator.state = state["np_rng"]


def __getattr__(name: str):
    # the runner imports this module, so it is re-exported lazily
    if name == "PPOTrainer":
        from prism.rl.runner import PPOTrainer
        return PPOTrainer
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
