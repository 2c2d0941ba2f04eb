"""Imitation learning: robomimic-format sequence datasets and BC-RNN-GMM training."""
from .dataset import (DatasetError, EmptySplitError, SequenceDataset, dataset_sha256, list_filter_keys,
                      read_env_args)
from .train import ILConfig, TrainingError, evaluate_nll, masked_nll, train_il

__all__ = [
    "DatasetError",
    "EmptySplitError",
    "SequenceDataset",
    "dataset_sha256",
    "list_filter_keys",
    "read_env_args",
    "ILConfig",
    "TrainingError",
    "evaluate_nll",
    "masked_nll",
    "train_il",
]
