"""Deployment export of a :class:`~prism.policies.gmm_rnn.GMMRNNPolicy`.

Step interface
--------------
The exported module computes one control step of the deterministic policy::

    action, h_new, c_new = module(obs, h, c)

    obs     float32 (B, obs_dim)                  raw (unnormalised) observation; the module
                                                  applies the policy's obs_mean / obs_std itself
    h, c    float32 (rnn_layers, B, rnn_hidden)   LSTM state; zeros at the start of an episode
    action  float32 (B, act_dim)                  mean of the most likely mixture mode, in [-1, 1]
    h_new, c_new                                  state to feed into the next step

Files written by :func:`export_policy` into ``out_dir``:

``policy_step.ts``    TorchScript (``torch.jit.load`` in Python or ``torch::jit::load`` in C++)
``policy_step.onnx``  ONNX (inputs ``obs``, ``h``, ``c``; outputs ``action``, ``h_new``, ``c_new``),
                      only if the ``onnx`` package is importable (the ``onnx`` extra:
                      ``pip install 'prism-robot[onnx]'``); otherwise the JSON says so under
                      ``onnx_skipped``
``policy_step.json``  the interface: dims, input/output names and shapes, obs_keys, task, ...

:func:`check_export_parity` replays a random observation sequence (carrying the hidden state)
through the exported TorchScript module and the PyTorch policy and returns the max abs difference.
"""
from __future__ import annotations

import copy
import json
import warnings
from pathlib import Path
from typing import Dict, Optional, Tuple, Union

import torch
import torch.nn as nn

from .gmm_rnn import GMMRNNPolicy, head_layout

__all__ = ["PolicyStep", "export_policy", "load_exported", "check_export_parity", "ONNX_SKIPPED"]

ONNX_SKIPPED = ("ONNX export skipped: the onnx package is not installed "
                "(pip install 'prism-robot[onnx]', or pip install onnx); the TorchScript export is complete")


class PolicyStep(nn.Module):
    """Scriptable single-step deterministic policy (see module docstring for the interface)."""

    def __init__(self, policy: GMMRNNPolicy):
        super().__init__()
        cfg = policy.config
        self.num_modes = int(cfg.num_modes)
        self.act_dim = int(cfg.act_dim)
        means = head_layout(self.num_modes, self.act_dim)[1]
        self.mean_lo, self.mean_hi = int(means.start), int(means.stop)  # ints: TorchScript has no slices
        self.rnn = copy.deepcopy(policy.rnn)
        self.mlp = copy.deepcopy(policy.mlp)
        self.head = copy.deepcopy(policy.head)
        self.register_buffer("obs_mean", policy.obs_mean.detach().clone())
        self.register_buffer("obs_std", policy.obs_std.detach().clone())

    def forward(self, obs: torch.Tensor, h: torch.Tensor, c: torch.Tensor
                ) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        x = ((obs - self.obs_mean) / self.obs_std).unsqueeze(1)
        out, (h_new, c_new) = self.rnn(x, (h, c))
        raw = self.head(self.mlp(out[:, 0]))
        K = self.num_modes
        A = self.act_dim
        logits = raw[:, :self.mean_lo]          # the logits come first
        means = torch.tanh(raw[:, self.mean_lo:self.mean_hi]).reshape(-1, K, A)
        idx = logits.argmax(dim=-1)
        action = means.gather(1, idx.view(-1, 1, 1).expand(-1, 1, A)).squeeze(1)
        return action, h_new, c_new


def _script(policy: GMMRNNPolicy):
    step = PolicyStep(policy).cpu().eval()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return torch.jit.script(step)


def export_policy(policy: GMMRNNPolicy, out_dir: Union[str, Path], meta: Optional[dict] = None,
                  onnx: bool = True) -> Dict[str, Path]:
    """Export ``policy`` to ``out_dir``; returns {"torchscript", "interface", ["onnx"]} -> path.
    ``meta`` (e.g. task, obs_keys) is copied into the interface JSON. ONNX export is attempted
    only when ``onnx`` is True and the ``onnx`` package is importable (if it is not, the JSON says
    so under ``onnx_skipped``); if it fails the error is recorded in the JSON under ``onnx_error``
    instead of raising."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = policy.config
    paths: Dict[str, Path] = {}

    scripted = _script(policy)
    ts_path = out_dir / "policy_step.ts"
    tmp = out_dir / ".policy_step.ts.tmp"
    scripted.save(str(tmp))
    tmp.replace(ts_path)
    paths["torchscript"] = ts_path

    L, H = cfg.rnn_layers, cfg.rnn_hidden
    info = {
        "format": "prism-policy-step",
        "format_version": 1,
        "obs_dim": cfg.obs_dim,
        "act_dim": cfg.act_dim,
        "rnn_layers": L,
        "rnn_hidden": H,
        "inputs": {"obs": ["B", cfg.obs_dim], "h": [L, "B", H], "c": [L, "B", H]},
        "outputs": {"action": ["B", cfg.act_dim], "h_new": [L, "B", H], "c_new": [L, "B", H]},
        "action": "mean of the most likely GMM mode (tanh-squashed, in [-1, 1])",
        "normalization": "applied inside the module; feed raw observations",
        "initial_state": "zeros",
        "policy_config": cfg.to_dict(),
    }
    if meta:
        info["meta"] = meta

    if onnx:
        try:
            import onnx as _onnx  # noqa: F401
        except ImportError:
            info["onnx_skipped"] = ONNX_SKIPPED
        else:
            onnx_path = out_dir / "policy_step.onnx"
            try:
                step = PolicyStep(policy).cpu().eval()
                h0 = torch.zeros(L, 1, H)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    torch.onnx.export(
                        step, (torch.zeros(1, cfg.obs_dim), h0, h0.clone()), str(onnx_path),
                        input_names=["obs", "h", "c"], output_names=["action", "h_new", "c_new"],
                        dynamic_axes={"obs": {0: "B"}, "h": {1: "B"}, "c": {1: "B"},
                                      "action": {0: "B"}, "h_new": {1: "B"}, "c_new": {1: "B"}},
                        dynamo=False)
                paths["onnx"] = onnx_path
            except Exception as e:  # optional path: never fail the export because of ONNX
                info["onnx_error"] = f"{type(e).__name__}: {e}"

    json_path = out_dir / "policy_step.json"
    json_path.write_text(json.dumps(info, indent=2, default=str))
    paths["interface"] = json_path
    return paths


def load_exported(path: Union[str, Path]) -> torch.jit.ScriptModule:
    """Load an exported TorchScript step module (a file or the export directory)."""
    path = Path(path)
    if path.is_dir():
        path = path / "policy_step.ts"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return torch.jit.load(str(path), map_location="cpu")


@torch.no_grad()
def check_export_parity(policy: GMMRNNPolicy, path: Union[str, Path], n_steps: int = 50,
                        batch_size: int = 3, seed: int = 0) -> float:
    """Max abs difference (over actions and hidden states, all steps) between the exported
    TorchScript module at ``path`` and ``policy.step(..., mode="mean_of_best")`` on a random
    observation sequence drawn around the policy's normalisation stats, carrying the state."""
    module = load_exported(path)
    policy = copy.deepcopy(policy).cpu().eval()
    g = torch.Generator().manual_seed(seed)
    D = policy.config.obs_dim
    mean, std = policy.obs_mean.cpu(), policy.obs_std.cpu()
    state = policy.initial_state(batch_size, device="cpu")
    h, c = state[0].clone(), state[1].clone()
    worst = 0.0
    for _ in range(n_steps):
        obs = mean + std * torch.randn(batch_size, D, generator=g)
        a_ref, _, state = policy.step(obs, state, mode="mean_of_best")
        a_exp, h, c = module(obs, h, c)
        worst = max(worst,
                    (a_ref - a_exp).abs().max().item(),
                    (state[0] - h).abs().max().item(),
                    (state[1] - c).abs().max().item())
    return worst
