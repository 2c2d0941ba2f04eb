"""Imitation learning: robomimic-format sequence datasets and BC-RNN-GMM training.

The dataset and trainer import PyTorch, so they load on first use; ``ILConfig`` (the settings)
does not need it."""
from importlib import import_module

from .config import ILConfig

_LAZY = {"DatasetError": "dataset", "EmptySplitError": "dataset", "SequenceDataset": "dataset",
         "dataset_sha256": "dataset", "list_filter_keys": "dataset", "read_env_args": "dataset",
         "TrainingError": "train", "evaluate_nll": "train", "masked_nll": "train", "train_il": "train"}

__all__ = ["ILConfig", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
