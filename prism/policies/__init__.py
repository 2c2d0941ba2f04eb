"""Policies: the BC-RNN-GMM policy, its actor-critic wrapper, checkpoints and deployment export."""
from .gmm_rnn import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_FORMAT_VERSION,
    ActorCritic,
    CheckpointError,
    GMMParams,
    GMMRNNConfig,
    GMMRNNPolicy,
    load_checkpoint,
    save_checkpoint,
)
from .export import PolicyStep, check_export_parity, export_policy, load_exported

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_FORMAT_VERSION",
    "ActorCritic",
    "CheckpointError",
    "GMMParams",
    "GMMRNNConfig",
    "GMMRNNPolicy",
    "load_checkpoint",
    "save_checkpoint",
    "PolicyStep",
    "check_export_parity",
    "export_policy",
    "load_exported",
]
