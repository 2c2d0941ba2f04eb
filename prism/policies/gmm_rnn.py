"""BC-RNN-GMM policy: an LSTM over observations with a Gaussian-mixture action head.

The policy models ``pi(a_t | o_<=t)`` as a mixture of ``K`` diagonal Gaussians whose parameters are
produced from the LSTM state (robomimic's BC-RNN-GMM, Eq. 1 of the PRISM paper)::

    pi(a | o) = sum_k softmax(logits)_k * N(a; tanh(mu_k), diag(softplus(s_k) + min_std)^2)

Observation normalisation lives inside the module (buffers ``obs_mean`` / ``obs_std``) so a
checkpoint or an exported step module carries it: callers always feed *raw* observations.

Evaluation modes (:meth:`GMMRNNPolicy.sample`):

``"stochastic"``
    sample a mode from the categorical, then a Gaussian sample from that mode.
``"low_noise"``
    robomimic's ``low_noise_eval``: the mode is still *sampled* from the categorical, but every
    scale is replaced by 1e-4, so the action is (up to 1e-4 noise) the mean of a sampled mode.
    This is what ``deterministic=True`` means when ``config.low_noise_eval`` is True (the default),
    matching robomimic's rollouts. It is not bit-deterministic: the mode choice is random.
``"mean_of_best"``
    the mean of the mode with the largest logit: fully deterministic. This is what
    ``deterministic=True`` means when ``config.low_noise_eval`` is False, and what the exported
    deployment module (:mod:`prism.policies.export`) computes.

Actions are *not* clipped here (Gaussian samples can leave [-1, 1]); the environment clips.

Checkpoints are written by :func:`save_checkpoint` and read back by :func:`load_checkpoint`, which
raises :class:`CheckpointError` naming the file and the problem.
"""
from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any, NamedTuple, Optional, Sequence, Tuple, Union

import torch
import torch.nn as nn
import torch.nn.functional as F

from prism.errors import CheckpointError, ConfigError
from prism.io import atomic_file
from prism.policies.config import GMMRNNConfig

CHECKPOINT_FORMAT = "prism-policy"
CHECKPOINT_FORMAT_VERSION = 1
LOW_NOISE_STD = 1e-4

LSTMState = Tuple[torch.Tensor, torch.Tensor]

__all__ = [
    "GMMRNNConfig",
    "GMMParams",
    "GMMRNNPolicy",
    "ActorCritic",
    "CheckpointError",
    "save_checkpoint",
    "load_checkpoint",
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_FORMAT_VERSION",
]


class GMMParams(NamedTuple):
    """Mixture parameters; leading dims are e.g. (B, T) or (B,)."""

    logits: torch.Tensor  # (..., K)
    means: torch.Tensor   # (..., K, A), in [-1, 1]
    scales: torch.Tensor  # (..., K, A), > 0


def head_layout(num_modes: int, act_dim: int) -> Tuple[slice, slice, slice]:
    """Where the head's outputs lie: mixture logits, pre-tanh means, pre-softplus scales. Means and
    scales are mode-major: mode k's action dim d is entry ``k * act_dim + d`` of its block."""
    K, A = num_modes, act_dim
    return slice(0, K), slice(K, K + K * A), slice(K + K * A, K + 2 * K * A)


def _mlp(in_dim: int, hidden: Sequence[int], act: type = nn.ReLU) -> Tuple[nn.Sequential, int]:
    layers: list = []
    d = in_dim
    for h in hidden:
        layers += [nn.Linear(d, h), act()]
        d = h
    return nn.Sequential(*layers), d


# ----------------------------------------------------------------------------------------------
# Policy
# ----------------------------------------------------------------------------------------------
class GMMRNNPolicy(nn.Module):
    """LSTM + GMM policy. See the module docstring for the distribution and evaluation modes."""

    def __init__(self, config: GMMRNNConfig):
        super().__init__()
        self.config = config
        D, A, K = config.obs_dim, config.act_dim, config.num_modes
        self.register_buffer("obs_mean", torch.zeros(D))
        self.register_buffer("obs_std", torch.ones(D))
        # runtime std clamp [lo, hi]; lo = 0 / hi = inf means "no clamp" (scales are >= min_std > 0)
        self.register_buffer("std_lo", torch.tensor(0.0))
        self.register_buffer("std_hi", torch.tensor(math.inf))
        self.rnn = nn.LSTM(D, config.rnn_hidden, config.rnn_layers, batch_first=True)
        self.mlp, feat_dim = _mlp(config.rnn_hidden, config.mlp_hidden)
        self.feature_dim = feat_dim
        self.head = nn.Linear(feat_dim, head_layout(K, A)[2].stop)

    # -- normalisation / clamps ------------------------------------------------------------------
    def set_normalization(self, mean, std) -> None:
        mean = torch.as_tensor(mean, dtype=torch.float32).reshape(-1)
        std = torch.as_tensor(std, dtype=torch.float32).reshape(-1)
        D = self.config.obs_dim
        if mean.numel() != D or std.numel() != D:
            raise ValueError(f"normalization stats must have {D} entries, got {mean.numel()} and {std.numel()}")
        if not (torch.isfinite(mean).all() and torch.isfinite(std).all() and (std > 0).all()):
            raise ValueError("normalization stats must be finite with std > 0")
        self.obs_mean.copy_(mean)
        self.obs_std.copy_(std)

    def normalize(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.obs_mean) / self.obs_std

    @torch.no_grad()
    def amplify_inputs(self, dims: Sequence[int], gain: float) -> None:
        """Divide the normalisation std of observation ``dims`` by ``gain`` and the first LSTM
        layer's weights on them by the same ``gain``: the function is unchanged, but the inputs are
        ``gain`` times larger, so an Adam step on those weights moves the output ``gain`` times
        further. Fine-tuning uses it to learn to use an input the imitation data made irrelevant."""
        _check_gain(gain)
        dims = list(dims)
        self.obs_std[dims] /= gain
        self.rnn.weight_ih_l0[:, dims] /= gain

    @torch.no_grad()
    def soften_action_means(self, dims: Sequence[int], gain: float) -> None:
        """Multiply the pre-tanh mean of action ``dims`` (every mode) by ``gain`` < 1.

        Imitation and refinement drive a binary action such as the gripper (the env thresholds it
        at 0) deep into tanh's flat tail, where a policy-gradient step barely moves it: a refined
        policy's gripper pre-activation is ~10 while it holds the cube, tanh' ~1e-8. The scale
        keeps every mean's sign, so the thresholded action of the mean (low-noise evaluation) is
        unchanged, and it makes tanh' large again, so fine-tuning can learn to let go."""
        _check_gain(gain)
        K, A = self.config.num_modes, self.config.act_dim
        first = head_layout(K, A)[1].start
        rows = [first + k * A + d for k in range(K) for d in dims]
        self.head.weight[rows] *= gain
        self.head.bias[rows] *= gain

    def set_std_bounds(self, lo: Optional[float], hi: Optional[float]) -> None:
        """Clamp mixture scales to ``[lo, hi]`` at runtime (None disables that side)."""
        lo_v = 0.0 if lo is None else float(lo)
        hi_v = math.inf if hi is None else float(hi)
        if lo_v < 0 or hi_v <= 0 or lo_v > hi_v:
            raise ValueError(f"invalid std bounds lo={lo!r} hi={hi!r}")
        self.std_lo.fill_(lo_v)
        self.std_hi.fill_(hi_v)

    @property
    def std_bounds(self) -> Tuple[Optional[float], Optional[float]]:
        lo, hi = float(self.std_lo), float(self.std_hi)
        return (None if lo == 0.0 else lo, None if math.isinf(hi) else hi)

    # -- recurrent state -------------------------------------------------------------------------
    def initial_state(self, batch_size: int, device=None) -> LSTMState:
        if device is None:
            device = self.obs_mean.device
        shape = (self.config.rnn_layers, batch_size, self.config.rnn_hidden)
        return torch.zeros(shape, device=device), torch.zeros(shape, device=device)

    @staticmethod
    def reset_state(state: LSTMState, done_mask) -> LSTMState:
        """Return a new state whose rows (batch entries) with ``done_mask`` True are zeroed, i.e.
        equal to :meth:`initial_state`; other rows are untouched. Call it with the ``done`` flags
        of the step just taken so the next step starts a fresh episode."""
        h, c = state
        done = torch.as_tensor(done_mask, device=h.device).reshape(-1).bool()
        if done.numel() != h.shape[1]:
            raise ValueError(f"done_mask has {done.numel()} entries for batch size {h.shape[1]}")
        keep = (~done).to(h.dtype).view(1, -1, 1)
        return h * keep, c * keep

    # -- forward ---------------------------------------------------------------------------------
    def features(self, obs_seq: torch.Tensor, state: Optional[LSTMState] = None) -> Tuple[torch.Tensor, LSTMState]:
        """obs_seq (B, T, D) raw observations -> (features (B, T, F), new_state)."""
        if obs_seq.dim() != 3 or obs_seq.shape[-1] != self.config.obs_dim:
            raise ValueError(f"expected obs_seq of shape (B, T, {self.config.obs_dim}), got {tuple(obs_seq.shape)}")
        if state is None:
            state = self.initial_state(obs_seq.shape[0], obs_seq.device)
        out, new_state = self.rnn(self.normalize(obs_seq), state)
        return self.mlp(out), new_state

    def gmm_params(self, feats: torch.Tensor) -> GMMParams:
        K, A = self.config.num_modes, self.config.act_dim
        logit_rows, mean_rows, scale_rows = head_layout(K, A)
        raw = self.head(feats)
        lead = raw.shape[:-1]
        logits = raw[..., logit_rows]
        means = torch.tanh(raw[..., mean_rows]).reshape(*lead, K, A)
        scales = F.softplus(raw[..., scale_rows]).reshape(*lead, K, A) + self.config.min_std
        scales = torch.maximum(torch.minimum(scales, self.std_hi), self.std_lo)
        return GMMParams(logits, means, scales)

    def forward(self, obs_seq: torch.Tensor, state: Optional[LSTMState] = None) -> Tuple[GMMParams, LSTMState]:
        feats, new_state = self.features(obs_seq, state)
        return self.gmm_params(feats), new_state

    # -- distribution ----------------------------------------------------------------------------
    @staticmethod
    def log_prob(params: GMMParams, actions: torch.Tensor) -> torch.Tensor:
        """Exact mixture log-likelihood; actions (..., A) -> (...)."""
        logits, means, scales = params
        a = actions.unsqueeze(-2)  # (..., 1, A)
        z = (a - means) / scales
        comp = (-0.5 * z * z - torch.log(scales) - 0.5 * math.log(2 * math.pi)).sum(-1)  # (..., K)
        return torch.logsumexp(F.log_softmax(logits, dim=-1) + comp, dim=-1)

    @staticmethod
    def distribution(params: GMMParams) -> torch.distributions.Distribution:
        """The equivalent ``torch.distributions`` object (for reference / testing)."""
        D = torch.distributions
        return D.MixtureSameFamily(D.Categorical(logits=params.logits),
                                   D.Independent(D.Normal(params.means, params.scales), 1))

    def _resolve_mode(self, deterministic: bool, mode: Optional[str]) -> str:
        if mode is None:
            if not deterministic:
                return "stochastic"
            return "low_noise" if self.config.low_noise_eval else "mean_of_best"
        if mode not in ("stochastic", "low_noise", "mean_of_best"):
            raise ValueError(f"unknown sampling mode {mode!r}")
        return mode

    def sample(self, params: GMMParams, deterministic: bool = False, mode: Optional[str] = None,
               generator: Optional[torch.Generator] = None) -> torch.Tensor:
        """Draw actions (..., A). ``mode`` overrides ``deterministic``: "stochastic", "low_noise"
        (robomimic low_noise_eval: sampled mode, std 1e-4) or "mean_of_best" (argmax-logit mean)."""
        mode = self._resolve_mode(deterministic, mode)
        logits, means, scales = params
        K, A = means.shape[-2], means.shape[-1]
        if mode == "mean_of_best":
            idx = logits.argmax(-1)
        else:
            probs = torch.softmax(logits.detach(), -1).reshape(-1, K)
            idx = torch.multinomial(probs, 1, generator=generator).reshape(logits.shape[:-1])
        gidx = idx[..., None, None].expand(*idx.shape, 1, A)
        mu = means.gather(-2, gidx).squeeze(-2)
        if mode == "mean_of_best":
            return mu
        std = scales.gather(-2, gidx).squeeze(-2)
        if mode == "low_noise":
            std = torch.full_like(std, LOW_NOISE_STD)
        noise = torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)
        return mu + std * noise

    def entropy_estimate(self, params: GMMParams, n_samples: int = 1,
                         generator: Optional[torch.Generator] = None) -> torch.Tensor:
        """Monte-Carlo estimate of the mixture entropy, shape = leading dims of params.
        (Differentiable through the log-prob only; samples are treated as constants.)"""
        total = 0.0
        for _ in range(n_samples):
            with torch.no_grad():
                a = self.sample(params, mode="stochastic", generator=generator)
            total = total - self.log_prob(params, a)
        return total / n_samples

    def step(self, obs: torch.Tensor, state: Optional[LSTMState] = None, deterministic: bool = False,
             mode: Optional[str] = None, generator: Optional[torch.Generator] = None
             ) -> Tuple[torch.Tensor, torch.Tensor, LSTMState]:
        """One timestep for rollouts: obs (B, D) -> (action (B, A), log_prob (B,), new_state).
        ``log_prob`` is the action's log-likelihood under the policy's mixture (with the runtime
        std clamp), whichever sampling mode produced it."""
        params, new_state = self.forward(obs.unsqueeze(1), state)
        params = GMMParams(*(p.squeeze(1) for p in params))
        action = self.sample(params, deterministic=deterministic, mode=mode, generator=generator)
        return action, self.log_prob(params, action), new_state


# ----------------------------------------------------------------------------------------------
# Actor-critic for RL fine-tuning
# ----------------------------------------------------------------------------------------------
class ActorCritic(nn.Module):
    """A :class:`GMMRNNPolicy` actor plus an MLP critic on the actor-normalised observation."""

    def __init__(self, config: GMMRNNConfig, actor: Optional[GMMRNNPolicy] = None):
        super().__init__()
        self.config = config
        self.actor = actor if actor is not None else GMMRNNPolicy(config)
        body, d = _mlp(config.obs_dim, config.critic_hidden, act=nn.Tanh)
        out = nn.Linear(d, 1)
        nn.init.orthogonal_(out.weight, gain=1.0)
        nn.init.zeros_(out.bias)
        self.critic = nn.Sequential(body, out)

    @classmethod
    def from_policy(cls, policy: GMMRNNPolicy, critic_hidden: Optional[Sequence[int]] = None,
                    copy_actor: bool = True) -> "ActorCritic":
        """Attach a freshly initialised critic; the actor's weights (and normalisation) are kept
        exactly. With ``copy_actor`` (default) the actor is a deep copy so ``policy`` is untouched."""
        cfg = GMMRNNConfig.from_dict(policy.config.to_dict())
        if critic_hidden is not None:
            cfg.critic_hidden = tuple(int(h) for h in critic_hidden)
        actor = copy.deepcopy(policy) if copy_actor else policy
        actor.config = cfg
        return cls(cfg, actor)

    @torch.no_grad()
    def amplify_inputs(self, dims: Sequence[int], gain: float) -> None:
        """:meth:`GMMRNNPolicy.amplify_inputs` for the actor, with the critic's first layer
        rescaled to match (it reads the actor-normalised observation), so both are unchanged."""
        self.actor.amplify_inputs(dims, gain)
        first = next(m for m in self.critic.modules() if isinstance(m, nn.Linear))
        first.weight[:, list(dims)] /= gain

    def soften_action_means(self, dims: Sequence[int], gain: float) -> None:
        """:meth:`GMMRNNPolicy.soften_action_means` (the critic does not read actions)."""
        self.actor.soften_action_means(dims, gain)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """obs (..., D) raw -> value (...)."""
        return self.critic(self.actor.normalize(obs)).squeeze(-1)

    def forward(self, obs_seq: torch.Tensor, state: Optional[LSTMState] = None):
        """obs_seq (B, T, D) -> (GMMParams, values (B, T), new_state)."""
        params, new_state = self.actor(obs_seq, state)
        return params, self.value(obs_seq), new_state


def _check_gain(gain: float) -> None:
    if not (isinstance(gain, (int, float)) and math.isfinite(gain) and gain > 0):
        raise ConfigError(f"input gain must be a finite number > 0, got {gain!r}")


# ----------------------------------------------------------------------------------------------
# Checkpoints
# ----------------------------------------------------------------------------------------------
_RESERVED = ("format", "format_version", "config", "state_dict", "kind")


def save_checkpoint(path: Union[str, Path], policy: Union[GMMRNNPolicy, ActorCritic],
                    extra: Optional[dict] = None) -> Path:
    """Atomically write ``policy`` (a GMMRNNPolicy or an ActorCritic) plus ``extra`` metadata
    (task, obs_keys, dataset_sha256, epoch, optimizer state, ...) to ``path``.

    ``extra`` values should be tensors / plain Python containers / numbers / strings so the file
    loads with ``weights_only=True``."""
    path = Path(path)
    extra = dict(extra or {})
    clash = [k for k in _RESERVED if k in extra]
    if clash:
        raise ValueError(f"extra may not contain reserved keys {clash}")
    kind = "actor_critic" if isinstance(policy, ActorCritic) else "policy"
    payload = {
        "format": CHECKPOINT_FORMAT,
        "format_version": CHECKPOINT_FORMAT_VERSION,
        "kind": kind,
        "config": policy.config.to_dict(),
        "state_dict": {k: v.detach().cpu().clone() for k, v in policy.state_dict().items()},
    }
    payload.update(extra)
    with atomic_file(path, "wb", durable=True) as f:
        torch.save(payload, f)
    return path


def _scan_checkpoint(path: Path) -> Tuple[bool, Optional[str]]:
    """(whether ``path`` is a well-formed torch zip checkpoint, the ``format`` string of the dict it
    holds or None), read from its pickle's opcodes without unpickling anything."""
    import pickletools
    import zipfile
    fmt, prev = None, None
    try:
        with zipfile.ZipFile(path) as zf:
            name = next(n for n in zf.namelist() if n == "data.pkl" or n.endswith("/data.pkl"))
            data = zf.read(name)
        for op, arg, _ in pickletools.genops(data):
            if fmt is None and isinstance(arg, str) and "UNICODE" in op.name:
                if prev == "format":
                    fmt = arg
                prev = arg
    except Exception:
        return False, None
    return True, fmt


def _unreadable_checkpoint_message(path: Path, exc: Exception) -> str:
    import re
    well_formed, fmt = _scan_checkpoint(path)
    if fmt == "prism-ppo":
        policy = path.parent / "policy.pt"
        state = "" if policy.exists() else " (not written yet: it is saved when refinement finishes)"
        return (f"checkpoint {path}: this is a refinement resume checkpoint (format 'prism-ppo': weights, "
                f"optimizer and env state for `--resume`), not a policy; use the refined policy "
                f"{policy}{state}")
    if well_formed:
        kind = f" (format {fmt!r})" if fmt else ""
        return (f"checkpoint {path}: not a PRISM policy checkpoint{kind}: it holds Python "
                f"objects that only an unsafe (weights_only=False) load would create; PRISM policies "
                f"are policy.pt (refine, personalize) and best.pt (il train)")
    text = re.sub(r"\x1b\[[0-9;]*m", "", str(exc)).strip()
    first = text.splitlines()[0].strip() if text else ""
    if "weights only load failed" in first.lower():   # torch's advice on unsafe loading does not apply
        first = "no pickled data in a torch zip archive"
    if len(first) > 160:
        first = first[:160] + "..."
    return (f"checkpoint {path}: not a readable torch checkpoint (corrupt, truncated or not a "
            f"torch file?): {type(exc).__name__}: {first}")


def load_checkpoint(path: Union[str, Path], expected_task: Optional[str] = None,
                    expected_obs_dim: Optional[int] = None, map_location: Any = "cpu",
                    actor_only: bool = False) -> Tuple[Union[GMMRNNPolicy, ActorCritic], dict]:
    """Load a checkpoint written by :func:`save_checkpoint`.

    Returns ``(model, meta)`` where ``model`` is a GMMRNNPolicy (or an ActorCritic if one was
    saved, unless ``actor_only``) in eval mode, and ``meta`` is every other key of the file
    (``config``, ``kind``, ``task``, ``epoch``, ...). Raises :class:`CheckpointError` for a
    missing / unreadable file, wrong format or version, a task or obs_dim mismatch."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"checkpoint {path}: file not found")
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path}: not a regular file")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as e:  # corrupt, truncated, not a torch file, unsafe pickle
        raise CheckpointError(_unreadable_checkpoint_message(path, e)) from e
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        fmt = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"checkpoint {path}: wrong format {fmt!r}, expected {CHECKPOINT_FORMAT!r}")
    ver = payload.get("format_version")
    if ver != CHECKPOINT_FORMAT_VERSION:
        raise CheckpointError(f"checkpoint {path}: unsupported format_version {ver!r} "
                              f"(this code reads version {CHECKPOINT_FORMAT_VERSION})")
    try:
        cfg = GMMRNNConfig.from_dict(payload["config"])
    except Exception as e:
        raise CheckpointError(f"checkpoint {path}: invalid policy config: {e}") from e
    if expected_task is not None and payload.get("task") != expected_task:
        raise CheckpointError(f"checkpoint {path}: task mismatch: checkpoint is for "
                              f"{payload.get('task')!r}, expected {expected_task!r}")
    if expected_obs_dim is not None and cfg.obs_dim != int(expected_obs_dim):
        raise CheckpointError(f"checkpoint {path}: obs_dim mismatch: checkpoint has {cfg.obs_dim}, "
                              f"expected {int(expected_obs_dim)} (trained on another observation layout: "
                              f"train it again from demos recorded with this version)")
    kind = payload.get("kind", "policy")
    model: nn.Module = ActorCritic(cfg) if kind == "actor_critic" else GMMRNNPolicy(cfg)
    try:
        model.load_state_dict(payload["state_dict"])
    except Exception as e:
        raise CheckpointError(f"checkpoint {path}: state_dict does not match the config: {e}") from e
    if actor_only and isinstance(model, ActorCritic):
        model = model.actor
    model.eval()
    meta = {k: v for k, v in payload.items() if k != "state_dict"}
    return model, meta
