"""The settings of behaviour-cloning training (:func:`prism.il.train.train_il`).

Kept apart from the trainer so that reading or printing settings (``prism config``, the CLI's
help) does not import PyTorch.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import List, Optional, Tuple

from prism.errors import ConfigError
from prism.policies.config import GMMRNNConfig, PolicyShape


@dataclass
class ILConfig(PolicyShape):
    """Training settings, after the policy's shape (:class:`PolicyShape`'s fields, defined there)."""
    epochs: int = 100
    batch_size: int = 100
    lr: float = 1e-4
    weight_decay: float = 0.0
    # Gaussian noise added to training observations, in units of each dimension's dataset std: a
    # regularizer for small datasets (the policy must not latch onto exact demo states)
    obs_noise: float = 0.0
    seq_length: int = 10
    grad_clip: Optional[float] = None      # max grad L2 norm; None = no clipping (robomimic default)
    seed: int = 0
    eval_every_epochs: int = 10
    eval_episodes: int = 50                # for the caller's evaluate_fn; recorded in config.json
    num_threads: int = 1                   # torch intra-op threads during training
    steps_per_epoch: Optional[int] = None  # None = one pass over all windows
    max_valid_batches: Optional[int] = None
    obs_keys: Optional[List[str]] = None   # None = env_args env_kwargs.obs_keys
    train_filter_key: Optional[str] = "train"
    valid_filter_key: Optional[str] = "valid"
    successful_only: bool = True
    device: str = "cpu"
    # observation keys the imitation policy must not rely on: their normalization std is set so large
    # that the network sees ~0 there. Default: the previous action, the classic "copycat" shortcut of
    # behavior cloning (a binary gripper command is best predicted by repeating the last one).
    ignore_obs_keys: Tuple[str, ...] = ("prev_action",)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.obs_keys is not None:
            self.obs_keys = [str(k) for k in self.obs_keys]
        if self.epochs < 1 or self.batch_size < 1 or self.seq_length < 1 or self.eval_every_epochs < 1:
            raise ConfigError("epochs, batch_size, seq_length and eval_every_epochs must be >= 1")
        if not self.lr > 0:
            raise ConfigError(f"lr must be > 0, got {self.lr!r}")

    def policy_config(self, obs_dim: int, act_dim: int) -> GMMRNNConfig:
        return GMMRNNConfig(obs_dim=obs_dim, act_dim=act_dim, **self.shape())

    def to_dict(self) -> dict:
        d = asdict(self)
        d["mlp_hidden"] = list(self.mlp_hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ILConfig":
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in dict(d).items() if k in names})
