"""Rollout storage for the recurrent PPO: the per-step tensors of one rollout, GAE, and the views
the update iterates (flat steps for the critic, padded recurrent segments for the actor).

Recurrence: the storage keeps the LSTM state at every step; ``actor_segments`` cuts the rollout into
chunks of ``bptt_len`` steps, splits chunks at episode starts into padded segments, and gives each
segment its stored initial state, so one LSTM call replays a minibatch (truncated back-propagation
through time).
"""
from __future__ import annotations

import torch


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


def split_segments(tensors: dict, starts: torch.Tensor, L: int) -> dict:
    """Cut (S, L) chunks at episode starts into padded segments, so one LSTM call replays a
    minibatch: a segment never crosses an episode boundary and starts from its stored state.
    Returns each tensor as (R, L, ...), ``mask`` (R, L) of real steps, ``length`` (R,) the real steps
    of each segment and ``seg`` = (chunk, offset) of every segment's first step."""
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
    out["length"] = length
    out["seg"] = (seg_s, seg_a)
    return out


class RolloutStorage:
    """One rollout of ``T`` steps from ``N`` envs; ``last_value`` is the critic's value of the
    observation after the last step (the GAE bootstrap)."""

    def __init__(self, T: int, N: int, obs_dim: int, act_dim: int, layers: int, hidden: int):
        self.T, self.N = T, N
        self.obs = torch.zeros(T, N, obs_dim)
        self.actions = torch.zeros(T, N, act_dim)
        self.logp = torch.zeros(T, N)
        self.rewards = torch.zeros(T, N)
        self.dones = torch.zeros(T, N)
        self.starts = torch.zeros(T, N)        # 1 where step t is the first of an episode
        self.values = torch.zeros(T, N)        # the critic's, filled after the rollout in one pass
        self.h = torch.zeros(T, layers, N, hidden)
        self.c = torch.zeros(T, layers, N, hidden)
        self.last_value = torch.zeros(N)

    def add_observation(self, t: int, obs, hidden, starts) -> None:
        """Step t's observation, the LSTM state (h, c) the policy acts from, and episode starts."""
        self.obs[t], self.h[t], self.c[t], self.starts[t] = obs, hidden[0], hidden[1], starts

    def add_action(self, t: int, actions, logp) -> None:
        self.actions[t], self.logp[t] = actions, logp

    def add_outcome(self, t: int, rewards, dones) -> None:
        """Step t's rewards and dones (terminated or truncated)."""
        self.rewards[t], self.dones[t] = rewards, dones

    def advantages(self, gamma: float, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
        """GAE (advantages, returns) of the stored rollout, each (T, N)."""
        return compute_gae(self.rewards, self.values, self.dones, self.last_value, gamma, lam)

    def critic_batch(self, ret: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Every stored step flat: observations (T*N, obs_dim) and returns (T*N,)."""
        T, N = self.T, self.N
        return self.obs.reshape(T * N, -1), ret.reshape(T * N)

    def actor_segments(self, adv: torch.Tensor, ret: torch.Tensor, L: int) -> dict:
        """The rollout as padded recurrent segments of at most ``L`` steps (see ``split_segments``),
        plus each segment's initial LSTM state ``h0``/``c0`` (layers, R, H). Steps past the last
        whole chunk of ``L`` are left out."""
        T, N = self.T, self.N
        n_chunks = T // L

        def chunk(x):  # (T, N, ...) -> (n_chunks * N, L, ...)
            x = x[:n_chunks * L].reshape(n_chunks, L, N, *x.shape[2:])
            return x.transpose(1, 2).reshape(n_chunks * N, L, *x.shape[3:])

        hc = chunk(self.h.permute(0, 2, 1, 3))      # (S, L, layers, H)
        cc = chunk(self.c.permute(0, 2, 1, 3))
        seg = split_segments({"obs": chunk(self.obs), "act": chunk(self.actions), "logp": chunk(self.logp),
                              "adv": chunk(adv), "ret": chunk(ret)}, chunk(self.starts), L)
        s_idx, a_idx = seg["seg"]
        seg["h0"] = hc[s_idx, a_idx].permute(1, 0, 2).contiguous()   # (layers, R, H)
        seg["c0"] = cc[s_idx, a_idx].permute(1, 0, 2).contiguous()
        return seg

    def minibatches(self, n: int, count: int, generator: torch.Generator, equal: bool = False):
        """Index tensors covering ``range(n)`` in a random order: ``count`` minibatches of
        ``n // count`` and a remainder when ``n`` does not divide; with ``equal``, exactly ``count``
        of sizes within one of each other (a data-parallel training: every rank must take the same
        number of steps; ``check_layout`` keeps them non-empty)."""
        perm = torch.randperm(n, generator=generator)
        if equal:
            return torch.tensor_split(perm, count)
        size = max(1, n // count)
        return [perm[start:start + size] for start in range(0, n, size)]
