"""Policies: the BC-RNN-GMM policy, its actor-critic wrapper, checkpoints and deployment export.

Names load on first use, so that the settings (:mod:`prism.policies.config`) can be read without
importing PyTorch.
"""
from importlib import import_module

_HOME = {name: ".gmm_rnn" for name in (
    "CHECKPOINT_FORMAT", "CHECKPOINT_FORMAT_VERSION", "ActorCritic", "CheckpointError", "GMMParams",
    "GMMRNNPolicy", "load_checkpoint", "save_checkpoint")}
_HOME |= {name: ".export" for name in ("PolicyStep", "check_export_parity", "export_policy", "load_exported")}
_HOME |= {"GMMRNNConfig": ".config", "PolicyShape": ".config"}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    if name in _HOME:
        return getattr(import_module(_HOME[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
