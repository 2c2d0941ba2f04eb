"""The policy's settings: its shape (:class:`PolicyShape`, which imitation's settings also carry) and
the full :class:`GMMRNNConfig` a network is built from. Kept apart from the network so that reading
or printing settings does not import PyTorch."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Tuple

from prism.errors import ConfigError


@dataclass
class PolicyShape:
    """What the BC-RNN-GMM policy looks like; defined once, used by ``GMMRNNConfig`` and ``ILConfig``."""
    rnn_hidden: int = 128
    rnn_layers: int = 2
    mlp_hidden: Tuple[int, ...] = (128,)
    num_modes: int = 5
    min_std: float = 1e-4
    low_noise_eval: bool = True

    def __post_init__(self) -> None:
        self.mlp_hidden = tuple(int(h) for h in self.mlp_hidden)
        for name in ("rnn_hidden", "rnn_layers", "num_modes"):
            self._positive_int(name)
        if any(h < 1 for h in self.mlp_hidden):
            raise ConfigError(f"{type(self).__name__}.mlp_hidden sizes must be positive, got {self.mlp_hidden}")
        if not self.min_std > 0:
            raise ConfigError(f"{type(self).__name__}.min_std must be > 0, got {self.min_std!r}")

    def _positive_int(self, name: str) -> None:
        v = getattr(self, name)
        if isinstance(v, bool) or int(v) != v or v < 1:
            raise ConfigError(f"{type(self).__name__}.{name} must be a positive integer, got {v!r}")
        setattr(self, name, int(v))

    def shape(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(PolicyShape)}


@dataclass
class GMMRNNConfig(PolicyShape):
    obs_dim: int = field(kw_only=True)
    act_dim: int = 7
    critic_hidden: Tuple[int, ...] = (256, 256)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.critic_hidden = tuple(int(h) for h in self.critic_hidden)
        for name in ("obs_dim", "act_dim"):
            self._positive_int(name)
        if any(h < 1 for h in self.critic_hidden):
            raise ConfigError("GMMRNNConfig hidden sizes must be positive")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["mlp_hidden"] = list(self.mlp_hidden)
        d["critic_hidden"] = list(self.critic_hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "GMMRNNConfig":
        """Build from a dict; unknown keys are ignored (forward compatibility), missing ones take
        their defaults (``obs_dim`` is required)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in dict(d).items() if k in names})
