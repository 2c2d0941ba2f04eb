"""Sequence dataset over robomimic-format HDF5 demonstration files.

Layout read (robomimic's)::

    data/                      attrs: total, env_args (JSON: {"env_name", "type",
                               "env_kwargs": {..., "obs_keys": [...]}})
    data/demo_i/obs/<key>      (N, ...) per-step observations
    data/demo_i/next_obs/<key>
    data/demo_i/actions        (N, A)
    data/demo_i/rewards, dones, states
                               demo attrs: num_samples, success (0/1)
    mask/train, mask/valid     arrays of byte strings, e.g. b"demo_3"

Observations are the concatenation of the ``obs_keys`` (default: ``env_kwargs["obs_keys"]``, in
that order; an explicit ``obs_keys`` argument is used in the order given), each flattened to
(N, -1). Every timestep of every demo starts one window of ``seq_length`` steps; windows running
past the end of a demo are padded by repeating the demo's last frame (robomimic's
``pad_seq_length``) and ``mask`` is 0 on the padded steps.

Everything is read into memory once; :meth:`SequenceDataset.get_batch` gathers a batch of windows
with numpy fancy indexing (much faster than a DataLoader on a couple of cores).

Demos without a ``success`` attribute count as successful (robomimic's original human datasets
omit it and contain only successes).
"""
from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

try:
    import h5py
except ImportError as _e:  # pragma: no cover
    raise ImportError("prism.il.dataset needs h5py") from _e

import torch

from prism.errors import ConfigError, DatasetError

__all__ = ["DatasetError", "EmptySplitError", "SequenceDataset", "dataset_sha256", "list_filter_keys", "read_env_args"]

PathLike = Union[str, Path]
STD_FLOOR = 1e-3


class EmptySplitError(DatasetError):
    """The filter key selects no (successful) demos."""


def dataset_sha256(path: PathLike, chunk_size: int = 1 << 22) -> str:
    """Hex SHA-256 of the file's bytes."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"dataset {path}: file not found")
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            b = f.read(chunk_size)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def _open(path: Path) -> "h5py.File":
    if not path.exists():
        raise DatasetError(f"dataset {path}: file not found")
    if not path.is_file():
        raise DatasetError(f"dataset {path}: not a regular file")
    try:
        return h5py.File(path, "r")
    except (OSError, ValueError) as e:
        raise DatasetError(f"dataset {path}: not a readable HDF5 file (truncated or corrupt?): {e}") from e


def _decode(x) -> str:
    return x.decode("utf-8") if isinstance(x, (bytes, np.bytes_)) else str(x)


def _read_env_args(f: "h5py.File", path: Path) -> dict:
    raw = f["data"].attrs.get("env_args")
    if raw is None:
        return {}
    try:
        env_args = json.loads(_decode(raw))
    except (TypeError, ValueError) as e:
        raise DatasetError(f"dataset {path}: data.attrs['env_args'] is not valid JSON: {e}") from e
    if not isinstance(env_args, dict):
        raise DatasetError(f"dataset {path}: data.attrs['env_args'] must be a JSON object")
    return env_args


def read_env_args(path: PathLike) -> dict:
    """The parsed ``data.attrs['env_args']`` ({} if absent)."""
    path = Path(path)
    with _open(path) as f:
        if "data" not in f:
            raise DatasetError(f"dataset {path}: missing group 'data'")
        return _read_env_args(f, path)


def list_filter_keys(path: PathLike) -> List[str]:
    """Names under ``mask/`` (e.g. ["train", "valid"]); [] if there is no mask group."""
    path = Path(path)
    with _open(path) as f:
        return sorted(f["mask"].keys()) if "mask" in f else []


def _demo_sort_key(name: str):
    m = re.search(r"(\d+)$", name)
    return (0, int(m.group(1)), name) if m else (1, 0, name)


class SequenceDataset(torch.utils.data.Dataset):
    """Fixed-length windows over robomimic HDF5 demos (see the module docstring).

    ``filter_key`` selects demos via ``mask/<filter_key>`` (None = all demos);
    ``extra_paths`` are further files with the same layout whose demos (same filter key, if it
    exists in that file, else all demos) are appended.
    """

    def __init__(self, path: PathLike, obs_keys: Optional[Sequence[str]] = None,
                 filter_key: Optional[str] = "train", seq_length: int = 10,
                 successful_only: bool = True, extra_paths: Sequence[PathLike] = (),
                 segments: Optional[Sequence[str]] = None):
        if int(seq_length) < 1:
            raise ConfigError(f"seq_length must be >= 1, got {seq_length!r}")
        self.path = Path(path)
        self.extra_paths = [Path(p) for p in extra_paths]
        self.seq_length = int(seq_length)
        self.filter_key = filter_key
        self.successful_only = bool(successful_only)
        # keep only the frames of these primitive segments (e.g. ("reach", "grasp")): the span from
        # the first listed segment's start to the last one's end in each demo
        self.segments = tuple(segments) if segments else None

        obs_parts: List[np.ndarray] = []
        act_parts: List[np.ndarray] = []
        self.demo_names: List[str] = []          # "demo_3" or "<file>:demo_3" for extra files
        self.demo_lengths: List[int] = []
        self.env_args: dict = {}
        self.obs_key_dims: Dict[str, int] = {}
        self.num_skipped_unsuccessful = 0
        self.obs_keys: List[str] = list(obs_keys) if obs_keys is not None else []

        for i, p in enumerate([self.path] + self.extra_paths):
            self._load_file(p, is_main=(i == 0), explicit_keys=obs_keys is not None,
                            obs_parts=obs_parts, act_parts=act_parts)

        if not self.demo_lengths:
            files = ", ".join(str(p) for p in [self.path] + self.extra_paths)
            if self.successful_only and self.num_skipped_unsuccessful:
                raise EmptySplitError(f"dataset {files}: no successful demos for filter key {filter_key!r} "
                                   f"({self.num_skipped_unsuccessful} unsuccessful demos skipped; "
                                   f"pass successful_only=False to use them)")
            raise EmptySplitError(f"dataset {files}: no demos for filter key {filter_key!r}")

        self.obs = np.ascontiguousarray(np.concatenate(obs_parts, 0), dtype=np.float32)
        self.actions = np.ascontiguousarray(np.concatenate(act_parts, 0), dtype=np.float32)
        lengths = np.asarray(self.demo_lengths, dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        ends = starts + lengths
        # one window per frame: global start index and the last real index of its demo
        self._win_start = np.arange(int(lengths.sum()), dtype=np.int64)
        self._win_last = np.repeat(ends - 1, lengths)
        self._offsets = np.arange(self.seq_length, dtype=np.int64)
        self.demo_starts = starts

    # ------------------------------------------------------------------------------------------
    def _load_file(self, p: Path, is_main: bool, explicit_keys: bool, obs_parts, act_parts) -> None:
        with _open(p) as f:
            try:
                self._load_open_file(f, p, is_main, explicit_keys, obs_parts, act_parts)
            except DatasetError:
                raise
            except (OSError, KeyError, ValueError, RuntimeError) as e:
                raise DatasetError(f"dataset {p}: failed to read (truncated or corrupt?): {e}") from e

    def _load_open_file(self, f, p: Path, is_main: bool, explicit_keys: bool, obs_parts, act_parts) -> None:
        if "data" not in f or not isinstance(f["data"], h5py.Group):
            raise DatasetError(f"dataset {p}: missing group 'data'")
        data = f["data"]
        env_args = _read_env_args(f, p)
        if is_main:
            self.env_args = env_args
            if not explicit_keys:
                keys = (env_args.get("env_kwargs") or {}).get("obs_keys")
                if not keys:
                    raise DatasetError(f"dataset {p}: no obs_keys given and data.attrs['env_args'] has no "
                                       f"env_kwargs.obs_keys")
                self.obs_keys = [str(k) for k in keys]

        if self.filter_key is None:
            names = list(data.keys())
        else:
            mask_path = f"mask/{self.filter_key}"
            if mask_path not in f:
                if is_main:
                    raise DatasetError(f"dataset {p}: missing filter key {mask_path!r} "
                                       f"(available: {sorted(f['mask'].keys()) if 'mask' in f else []})")
                names = list(data.keys())
            else:
                names = [_decode(x) for x in np.asarray(f[mask_path][()]).reshape(-1)]
        names = sorted(dict.fromkeys(names), key=_demo_sort_key)
        prefix = "" if is_main else f"{p.name}:"

        for name in names:
            where = f"dataset {p}, demo {name!r}"
            if name not in data or not isinstance(data[name], h5py.Group):
                raise DatasetError(f"{where}: listed in mask/{self.filter_key} but missing from 'data'")
            demo = data[name]
            if self.successful_only and "success" in demo.attrs and not bool(int(np.asarray(demo.attrs["success"]).reshape(-1)[0])):
                self.num_skipped_unsuccessful += 1
                continue
            if "actions" not in demo:
                raise DatasetError(f"{where}: missing field 'actions'")
            if "obs" not in demo:
                raise DatasetError(f"{where}: missing field 'obs'")
            actions = self._read(demo["actions"], f"{where}, field 'actions'")
            if actions.ndim != 2:
                raise DatasetError(f"{where}, field 'actions': expected shape (N, A), got {actions.shape}")
            n = actions.shape[0]
            if n == 0:
                raise DatasetError(f"{where}: demo has no samples")
            if "num_samples" in demo.attrs and int(demo.attrs["num_samples"]) != n:
                raise DatasetError(f"{where}: attrs num_samples={int(demo.attrs['num_samples'])} but "
                                   f"'actions' has {n} rows")
            parts = []
            for key in self.obs_keys:
                if key not in demo["obs"]:
                    raise DatasetError(f"{where}: missing field 'obs/{key}'")
                x = self._read(demo["obs"][key], f"{where}, field 'obs/{key}'")
                if x.shape[0] != n:
                    raise DatasetError(f"{where}, field 'obs/{key}': {x.shape[0]} rows but 'actions' has {n}")
                x = x.reshape(n, -1)
                d = x.shape[1]
                if self.obs_key_dims.setdefault(key, d) != d:
                    raise DatasetError(f"{where}, field 'obs/{key}': obs dims inconsistent: dim {d}, "
                                       f"earlier demos have {self.obs_key_dims[key]}")
                parts.append(x)
            if act_parts and act_parts[0].shape[1] != actions.shape[1]:
                raise DatasetError(f"{where}, field 'actions': action dim {actions.shape[1]}, earlier demos "
                                   f"have {act_parts[0].shape[1]}")
            obs = np.concatenate(parts, axis=1).astype(np.float32) if parts else np.zeros((n, 0), np.float32)
            if self.segments is not None:
                span = self._segment_span(demo, where)
                if span is None:
                    continue
                obs, actions, n = obs[span[0]:span[1]], actions[span[0]:span[1]], span[1] - span[0]
            if not np.isfinite(obs).all():
                raise DatasetError(f"{where}, field 'obs': contains NaN or inf")
            if not np.isfinite(actions).all():
                raise DatasetError(f"{where}, field 'actions': contains NaN or inf")
            obs_parts.append(obs)
            act_parts.append(actions.astype(np.float32))
            self.demo_names.append(prefix + name)
            self.demo_lengths.append(n)

    def _segment_span(self, demo, where: str) -> Optional[tuple]:
        """[start, end) covering the requested segments of one demo; None when it has none of them."""
        if "segments" not in demo or "names" not in demo["segments"] or "bounds" not in demo["segments"]:
            raise DatasetError(f"{where}: no primitive segments (segments/names, segments/bounds) to "
                               f"select {list(self.segments)} from")
        names = [_decode(x) for x in np.asarray(demo["segments/names"][()]).reshape(-1)]
        bounds = np.asarray(demo["segments/bounds"][()]).reshape(-1, 2)
        sel = [tuple(int(v) for v in b) for nm, b in zip(names, bounds) if nm in self.segments and b[1] > b[0]]
        if not sel:
            return None
        return min(b[0] for b in sel), max(b[1] for b in sel)

    @staticmethod
    def _read(ds, where: str) -> np.ndarray:
        if not isinstance(ds, h5py.Dataset):
            raise DatasetError(f"{where}: not an HDF5 dataset")
        try:
            return np.asarray(ds[()])
        except (OSError, ValueError, RuntimeError) as e:
            raise DatasetError(f"{where}: unreadable (truncated or corrupt file?): {e}") from e

    # ------------------------------------------------------------------------------------------
    @property
    def obs_dim(self) -> int:
        return int(self.obs.shape[1])

    @property
    def act_dim(self) -> int:
        return int(self.actions.shape[1])

    @property
    def env_name(self) -> Optional[str]:
        return self.env_args.get("env_name")

    @property
    def num_demos(self) -> int:
        return len(self.demo_lengths)

    @property
    def num_frames(self) -> int:
        return int(self.obs.shape[0])

    def __len__(self) -> int:
        return int(self._win_start.shape[0])

    def _indices(self, idx: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        raw = self._win_start[idx][..., None] + self._offsets           # (..., T)
        last = self._win_last[idx][..., None]
        return np.minimum(raw, last), (raw <= last).astype(np.float32)

    def __getitem__(self, i: int) -> Dict[str, np.ndarray]:
        n = len(self)
        if not -n <= int(i) < n:
            raise IndexError(i)
        frames, mask = self._indices(np.asarray(int(i) % n))
        return {"obs": self.obs[frames], "actions": self.actions[frames], "mask": mask}

    def get_batch(self, indices, device=None) -> Dict[str, torch.Tensor]:
        """Windows ``indices`` stacked: obs (B, T, D), actions (B, T, A), mask (B, T) tensors."""
        frames, mask = self._indices(np.asarray(indices, dtype=np.int64))
        out = {"obs": torch.from_numpy(self.obs[frames]),
               "actions": torch.from_numpy(self.actions[frames]),
               "mask": torch.from_numpy(mask)}
        if device is not None:
            out = {k: v.to(device) for k, v in out.items()}
        return out

    def obs_stats(self) -> Tuple[np.ndarray, np.ndarray]:
        """Per-dimension mean and std (floored at 1e-3) over every frame of this dataset."""
        x = self.obs.astype(np.float64)
        mean = x.mean(0)
        std = np.maximum(x.std(0), STD_FLOOR)
        return mean.astype(np.float32), std.astype(np.float32)

    def action_stats(self) -> Tuple[np.ndarray, np.ndarray]:
        x = self.actions.astype(np.float64)
        return x.mean(0).astype(np.float32), x.std(0).astype(np.float32)
