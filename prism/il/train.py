"""Behaviour-cloning training of the BC-RNN-GMM policy on robomimic-format HDF5 demos.

:func:`train_il` writes into ``out_dir``::

    config.json     the ILConfig, policy config, dataset path / hash, task, obs_keys
    metrics.csv     epoch, train_nll, valid_nll, eval_success, wall_s (one row per epoch)
    tb/             TensorBoard event files (train/nll, valid/nll, eval/success, ...)
    last.pt         written atomically at the end of every epoch (and on Ctrl-C): weights,
                    optimizer state, RNG states, epoch, config, normalisation stats, dataset
                    sha256, obs_keys, task. ``train_il(..., resume=True)`` continues from it and
                    produces the same weights as an uninterrupted run.
    best.pt         the best policy so far: by ``evaluate_fn`` success rate when given (evaluated
                    every ``eval_every_epochs`` and at the last epoch), else by validation NLL
                    (training NLL if the file has no ``mask/valid``).
    summary.json    status, epochs, best metric, wall time, dataset hash, ...

All checkpoints load with :func:`prism.policies.load_checkpoint`.

Every step of every window is supervised: the loss is the masked mean NLL of the GMM over
(batch, time), padded steps excluded. Batches are drawn from a permutation seeded by
``(seed, epoch)``, so an epoch's batches do not depend on what ran before it.
"""
from __future__ import annotations

import csv
import json
import math
import random
import time
import warnings
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Union

import numpy as np
import torch

import prism
from prism.errors import TrainingError
from prism.io import atomic_file
from prism.il.config import ILConfig  # noqa: F401  (its home; re-exported)
from prism.il.dataset import (EmptySplitError, SequenceDataset, dataset_sha256,
                              list_filter_keys)
from prism.interrupt import raise_if_interrupted
from prism.io import progress_mininterval
from prism.policies.gmm_rnn import (CheckpointError, GMMRNNPolicy, load_checkpoint,
                                    save_checkpoint)

__all__ = ["ILConfig", "TrainingError", "train_il", "masked_nll", "evaluate_nll"]

PathLike = Union[str, Path]
CSV_FIELDS = ["epoch", "train_nll", "valid_nll", "eval_success", "wall_s"]
# ILConfig fields that may differ between an interrupted run and its resumption
RESUME_MUTABLE = {"epochs", "eval_every_epochs", "eval_episodes", "num_threads", "device",
                  "max_valid_batches"}


# ----------------------------------------------------------------------------------------------
def mask_obs_keys(mean, std, obs_keys, key_dims: dict, ignore) -> tuple:
    """Blank out ``ignore`` keys of the flat observation via the normalization statistics."""
    mean, std = np.array(mean, dtype=np.float32), np.array(std, dtype=np.float32)
    if not ignore:
        return mean, std
    dims = key_dims
    off = 0
    for k in obs_keys:
        w = int(dims[k])
        if k in ignore:
            mean[off:off + w] = 0.0
            std[off:off + w] = 1e6
        off += w
    return mean, std


def masked_nll(policy: GMMRNNPolicy, batch: Dict[str, torch.Tensor]) -> torch.Tensor:
    """Mean NLL over the real (mask == 1) steps of a batch of windows."""
    params, _ = policy(batch["obs"])
    lp = policy.log_prob(params, batch["actions"])
    m = batch["mask"]
    return -(lp * m).sum() / m.sum().clamp_min(1.0)


@torch.no_grad()
def evaluate_nll(policy: GMMRNNPolicy, dataset: SequenceDataset, batch_size: int = 100,
                 max_batches: Optional[int] = None, device: str = "cpu") -> float:
    """Masked NLL averaged over every real step of every window in ``dataset``."""
    was_training = policy.training
    policy.eval()
    total, count = 0.0, 0.0
    n = len(dataset)
    for b, start in enumerate(range(0, n, batch_size)):
        if max_batches is not None and b >= max_batches:
            break
        batch = dataset.get_batch(np.arange(start, min(n, start + batch_size)), device=device)
        params, _ = policy(batch["obs"])
        lp = policy.log_prob(params, batch["actions"])
        total += float(-(lp * batch["mask"]).sum())
        count += float(batch["mask"].sum())
    policy.train(was_training)
    return total / max(count, 1.0)


def _epoch_indices(n: int, batch_size: int, steps_per_epoch: Optional[int], seed: int, epoch: int
                   ) -> List[np.ndarray]:
    g = torch.Generator().manual_seed((int(seed) * 1_000_003 + int(epoch)) % (2 ** 63))
    if steps_per_epoch is None:
        perm = torch.randperm(n, generator=g).numpy()
        return [perm[i:i + batch_size] for i in range(0, n, batch_size)]
    need = steps_per_epoch * batch_size
    chunks, have = [], 0
    while have < need:
        chunks.append(torch.randperm(n, generator=g).numpy())
        have += n
    flat = np.concatenate(chunks)[:need]
    return [flat[i * batch_size:(i + 1) * batch_size] for i in range(steps_per_epoch)]


def _get_rng() -> dict:
    np_state = np.random.get_state()
    py_state = random.getstate()
    return {
        "torch": torch.get_rng_state(),
        "numpy": [np_state[0], torch.from_numpy(np.asarray(np_state[1], dtype=np.int64)),
                  int(np_state[2]), int(np_state[3]), float(np_state[4])],
        "python": [py_state[0], list(py_state[1]), py_state[2]],
    }


def _set_rng(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    n = state["numpy"]
    np.random.set_state((n[0], n[1].numpy().astype(np.uint32), int(n[2]), int(n[3]), float(n[4])))
    p = state["python"]
    random.setstate((p[0], tuple(p[1]), p[2]))


def _fmt(x: Optional[float]) -> str:
    return "" if x is None else repr(float(x))


def _write_json(path: Path, obj: dict) -> None:
    with atomic_file(path) as f:
        f.write(json.dumps(obj, indent=2, default=str))


def _make_writer(log_dir: Path, purge_step: Optional[int]):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except Exception as e:  # tensorboard missing: keep training, just skip TB logs
        warnings.warn(f"TensorBoard logging disabled: {e}")
        return None
    return SummaryWriter(log_dir=str(log_dir), purge_step=purge_step)


def _rewrite_csv(path: Path, keep_upto_epoch: int) -> None:
    """Start metrics.csv fresh, or keep rows up to ``keep_upto_epoch`` (for resume)."""
    rows = []
    if keep_upto_epoch > 0 and path.exists():
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f) if r.get("epoch") and int(r["epoch"]) <= keep_upto_epoch]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        w.writerows(rows)


# ----------------------------------------------------------------------------------------------
def train_il(dataset_path: PathLike, out_dir: PathLike, cfg: Optional[ILConfig] = None,
             evaluate_fn: Optional[Callable[[GMMRNNPolicy], float]] = None,
             extra_datasets: Sequence[PathLike] = (), progress: bool = True,
             resume: bool = False) -> dict:
    """Train a GMMRNNPolicy by behaviour cloning; returns the summary dict (also summary.json).

    ``evaluate_fn(policy) -> success rate`` is called (policy in eval mode, under no_grad) every
    ``cfg.eval_every_epochs`` epochs and at the final epoch and selects ``best.pt``.
    ``extra_datasets`` are additional HDF5 files appended to the training split.
    If ``out_dir/last.pt`` exists, ``resume=True`` continues from it (``cfg.epochs`` may be raised;
    the other settings must match); ``resume=False`` refuses to overwrite it.

    Raises :class:`TrainingError` on a non-finite loss / gradient (``last.pt`` keeps the last
    good epoch) and re-raises KeyboardInterrupt after saving ``last.pt``.
    """
    cfg = cfg or ILConfig()
    dataset_path = Path(dataset_path)
    extra_datasets = [Path(p) for p in extra_datasets]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    last_path, best_path = out_dir / "last.pt", out_dir / "best.pt"
    csv_path, summary_path = out_dir / "metrics.csv", out_dir / "summary.json"
    if last_path.exists() and not resume:
        raise TrainingError(f"{last_path} already exists: pass resume=True to continue that run, "
                            f"or use a fresh out_dir")

    t_start = time.time()
    prism.warn_if_threads_spin()
    old_threads = torch.get_num_threads()
    torch.set_num_threads(max(1, int(cfg.num_threads)))
    device = torch.device(cfg.device)
    writer = None
    bar = None
    try:
        # ---- data ----------------------------------------------------------------------------
        train_ds = SequenceDataset(dataset_path, obs_keys=cfg.obs_keys, filter_key=cfg.train_filter_key,
                                   seq_length=cfg.seq_length, successful_only=cfg.successful_only,
                                   extra_paths=extra_datasets)
        valid_ds = None
        if cfg.valid_filter_key and cfg.valid_filter_key in list_filter_keys(dataset_path):
            try:
                valid_ds = SequenceDataset(dataset_path, obs_keys=train_ds.obs_keys,
                                           filter_key=cfg.valid_filter_key, seq_length=cfg.seq_length,
                                           successful_only=cfg.successful_only)
            except EmptySplitError as e:
                warnings.warn(f"no validation: {e}")
        sha = dataset_sha256(dataset_path)
        extra_info = [{"path": str(p), "sha256": dataset_sha256(p)} for p in extra_datasets]
        task = train_ds.env_name
        obs_keys = list(train_ds.obs_keys)
        pcfg = cfg.policy_config(train_ds.obs_dim, train_ds.act_dim)
        obs_mean, obs_std = train_ds.obs_stats()
        obs_mean, obs_std = mask_obs_keys(obs_mean, obs_std, train_ds.obs_keys, train_ds.obs_key_dims,
                                          cfg.ignore_obs_keys)

        # ---- model / optimiser / resume ------------------------------------------------------
        torch.manual_seed(cfg.seed)
        np.random.seed(cfg.seed % (2 ** 32))
        random.seed(cfg.seed)
        policy = GMMRNNPolicy(pcfg)
        policy.set_normalization(obs_mean, obs_std)
        policy.to(device)
        optimizer = torch.optim.Adam(policy.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, foreach=True)

        ts = {"epoch_completed": 0, "step_in_epoch": 0, "loss_sum": 0.0, "loss_count": 0,
              "best_value": None, "best_epoch": None, "wall_s": 0.0}
        resumed_from = None
        if resume and last_path.exists():
            try:
                loaded, meta = load_checkpoint(last_path, expected_task=task, expected_obs_dim=train_ds.obs_dim)
            except CheckpointError as e:
                raise TrainingError(f"cannot resume: {e}") from e
            if meta.get("dataset_sha256") != sha:
                raise TrainingError(f"cannot resume from {last_path}: it was trained on a dataset with "
                                    f"sha256 {meta.get('dataset_sha256')}, {dataset_path} has {sha}")
            old = dict(meta.get("il_config") or {})
            new = cfg.to_dict()
            diff = sorted(k for k in set(old) | set(new)
                          if k not in RESUME_MUTABLE and old.get(k) != new.get(k))
            if diff:
                raise TrainingError(f"cannot resume from {last_path}: config differs in {diff} "
                                    f"(only {sorted(RESUME_MUTABLE)} may change)")
            if "train_state" not in meta or "optimizer" not in meta:
                raise TrainingError(f"cannot resume from {last_path}: no training state in checkpoint")
            policy.load_state_dict(loaded.state_dict())
            optimizer.load_state_dict(meta["optimizer"])
            ts.update({k: v for k, v in meta["train_state"].items() if k != "rng"})
            _set_rng(meta["train_state"]["rng"])
            resumed_from = (ts["epoch_completed"], ts["step_in_epoch"])
        policy.train()

        _write_json(out_dir / "config.json", {
            "il_config": cfg.to_dict(), "policy_config": pcfg.to_dict(), "dataset_path": str(dataset_path),
            "dataset_sha256": sha, "extra_datasets": extra_info, "task": task, "obs_keys": obs_keys,
            "env_args": train_ds.env_args})
        _rewrite_csv(csv_path, ts["epoch_completed"])
        writer = _make_writer(out_dir / "tb", purge_step=ts["epoch_completed"] + 1 if resumed_from else None)

        if evaluate_fn is not None:
            metric_name, higher_better = "eval_success", True
        elif valid_ds is not None:
            metric_name, higher_better = "valid_nll", False
        else:
            metric_name, higher_better = "train_nll", False

        base_meta = {"task": task, "obs_keys": obs_keys, "dataset_sha256": sha,
                     "dataset_path": str(dataset_path), "extra_datasets": extra_info,
                     "il_config": cfg.to_dict(), "obs_mean": obs_mean.tolist(), "obs_std": obs_std.tolist(),
                     "env_args": json.dumps(train_ds.env_args)}

        def save_last(epoch_completed: int, step_in_epoch: int, loss_sum: float, loss_count: int,
                      rng: dict) -> None:
            state = dict(ts, epoch_completed=epoch_completed, step_in_epoch=step_in_epoch,
                         loss_sum=loss_sum, loss_count=loss_count,
                         wall_s=ts["wall_s"] + (time.time() - t_start), rng=rng)
            save_checkpoint(last_path, policy, dict(base_meta, epoch=epoch_completed,
                                                    optimizer=optimizer.state_dict(), train_state=state))

        n_windows = len(train_ds)
        steps_per_epoch = (cfg.steps_per_epoch if cfg.steps_per_epoch is not None
                           else math.ceil(n_windows / cfg.batch_size))
        start_epoch = ts["epoch_completed"] + 1
        done_steps = ts["epoch_completed"] * steps_per_epoch + ts["step_in_epoch"]
        bar_total = max(cfg.epochs * steps_per_epoch, done_steps)
        try:
            from tqdm.auto import tqdm
            bar = tqdm(total=bar_total, initial=done_steps, disable=not progress, desc="BC",
                       unit="step", dynamic_ncols=True, mininterval=progress_mininterval())
        except ImportError:  # pragma: no cover
            bar = None

        last_row: dict = {}
        status = "completed"
        # where this invocation's time goes: the gradient step itself vs everything around it
        split = dict.fromkeys(("batch", "gradient_step", "validation", "evaluation", "logs_checkpoints"), 0.0)
        steps_run = 0
        epoch, step, loss_sum, loss_count = start_epoch, ts["step_in_epoch"], ts["loss_sum"], ts["loss_count"]
        epoch_rng = _get_rng()
        try:
            for epoch in range(start_epoch, cfg.epochs + 1):
                raise_if_interrupted()
                # the global RNGs are not consumed by the training steps, so the state at the start
                # of the epoch is also the state to restore when resuming mid-epoch
                epoch_rng = _get_rng()
                batches = _epoch_indices(n_windows, cfg.batch_size, cfg.steps_per_epoch, cfg.seed, epoch)
                if epoch != start_epoch:
                    step, loss_sum, loss_count = 0, 0.0, 0
                if bar is not None:
                    bar.set_description(f"BC epoch {epoch}/{cfg.epochs}", refresh=False)
                grad_norm_sum = 0.0
                while step < len(batches):
                    t0 = time.perf_counter()
                    batch = train_ds.get_batch(batches[step], device=device)
                    if cfg.obs_noise > 0:  # seeded per (epoch, step): resuming replays the same noise
                        g = torch.Generator().manual_seed(cfg.seed * 1_000_003 + epoch * 100_003 + step)
                        noise = torch.randn(batch["obs"].shape, generator=g).to(batch["obs"].device)
                        batch = dict(batch, obs=batch["obs"] + cfg.obs_noise * policy.obs_std * noise)
                    t1 = time.perf_counter()
                    split["batch"] += t1 - t0
                    loss = masked_nll(policy, batch)
                    if not torch.isfinite(loss):
                        raise TrainingError(
                            f"non-finite training loss ({loss.item()}) at epoch {epoch}, step {step}; "
                            + (f"{last_path} keeps the last good state (epoch {ts['epoch_completed']})"
                               if last_path.exists() else "no checkpoint was written yet"))
                    optimizer.zero_grad(set_to_none=True)
                    loss.backward()
                    max_norm = cfg.grad_clip if cfg.grad_clip is not None else math.inf
                    gn = torch.nn.utils.clip_grad_norm_(policy.parameters(), max_norm)
                    if not torch.isfinite(gn):
                        raise TrainingError(
                            f"non-finite gradient norm at epoch {epoch}, step {step}; "
                            + (f"{last_path} keeps the last good state (epoch {ts['epoch_completed']})"
                               if last_path.exists() else "no checkpoint was written yet"))
                    optimizer.step()
                    split["gradient_step"] += time.perf_counter() - t1
                    steps_run += 1
                    grad_norm_sum += float(gn)
                    loss_sum += float(loss.detach())
                    loss_count += 1
                    step += 1
                    if bar is not None:
                        bar.update(1)
                        if step % 10 == 0 or step == len(batches):
                            bar.set_postfix(nll=f"{loss_sum / loss_count:.3f}", refresh=False)

                # ---- end of epoch: validation, evaluation, logs, checkpoints -----------------
                train_nll = loss_sum / max(loss_count, 1)
                t0 = time.perf_counter()
                valid_nll = (evaluate_nll(policy, valid_ds, cfg.batch_size, cfg.max_valid_batches, str(device))
                             if valid_ds is not None else None)
                t1 = time.perf_counter()
                split["validation"] += t1 - t0
                eval_success = None
                if evaluate_fn is not None and (epoch % cfg.eval_every_epochs == 0 or epoch == cfg.epochs):
                    policy.eval()
                    with torch.no_grad():
                        eval_success = float(evaluate_fn(policy))
                    policy.train()
                    if not math.isfinite(eval_success):
                        raise TrainingError(f"evaluate_fn returned {eval_success} at epoch {epoch}")
                t2 = time.perf_counter()
                split["evaluation"] += t2 - t1
                wall = ts["wall_s"] + (time.time() - t_start)
                row = {"epoch": epoch, "train_nll": train_nll, "valid_nll": valid_nll,
                       "eval_success": eval_success, "wall_s": wall}
                last_row = row
                with open(csv_path, "a", newline="") as f:
                    csv.DictWriter(f, fieldnames=CSV_FIELDS).writerow(
                        {k: (v if k == "epoch" else _fmt(v)) for k, v in row.items()})
                if writer is not None:
                    writer.add_scalar("train/nll", train_nll, epoch)
                    writer.add_scalar("train/grad_norm", grad_norm_sum / max(loss_count, 1), epoch)
                    if valid_nll is not None:
                        writer.add_scalar("valid/nll", valid_nll, epoch)
                    if eval_success is not None:
                        writer.add_scalar("eval/success", eval_success, epoch)
                    writer.add_scalar("time/wall_s", wall, epoch)
                    if split["gradient_step"] > 0:
                        writer.add_scalar("time/grad_steps_per_s", steps_run / split["gradient_step"], epoch)
                    writer.flush()

                value = {"eval_success": eval_success, "valid_nll": valid_nll, "train_nll": train_nll}[metric_name]
                if value is not None:
                    best = ts["best_value"]
                    if best is None or (value > best if higher_better else value < best):
                        ts["best_value"], ts["best_epoch"] = float(value), epoch
                        save_checkpoint(best_path, policy, dict(base_meta, epoch=epoch, best_metric=float(value),
                                                                best_metric_name=metric_name, metrics=row))
                save_last(epoch, 0, 0.0, 0, _get_rng())
                split["logs_checkpoints"] += time.perf_counter() - t2
                ts["epoch_completed"], ts["step_in_epoch"] = epoch, 0
                step, loss_sum, loss_count = 0, 0.0, 0
        except KeyboardInterrupt:
            status = "interrupted"
            if step > 0 or loss_count > 0:   # mid-epoch: keep the partial epoch's progress
                save_last(epoch - 1, step, loss_sum, loss_count, epoch_rng)
            else:
                save_last(ts["epoch_completed"], 0, 0.0, 0, _get_rng())
            raise
        except TrainingError:
            status = "failed"
            raise
        finally:
            if bar is not None:
                bar.close()
            if writer is not None:
                writer.close()
                writer = None
            summary = {
                "status": status,
                "epochs": cfg.epochs,
                "epochs_completed": ts["epoch_completed"],
                "resumed_from_epoch": None if resumed_from is None else resumed_from[0],
                "best_metric_name": metric_name,
                "best_metric": ts["best_value"],
                "best_epoch": ts["best_epoch"],
                "final_train_nll": last_row.get("train_nll"),
                "final_valid_nll": last_row.get("valid_nll"),
                "final_eval_success": last_row.get("eval_success"),
                "wall_s": ts["wall_s"] + (time.time() - t_start),
                # this invocation's: gradient steps per second of the whole and of the step alone
                "time_split_s": {k: round(v, 2) for k, v in split.items()},
                "grad_steps_per_s": round(steps_run / max(time.time() - t_start, 1e-9), 2),
                "grad_steps_per_s_step_only": round(steps_run / split["gradient_step"], 2)
                if split["gradient_step"] > 0 else None,
                "dataset_path": str(dataset_path),
                "dataset_sha256": sha,
                "extra_datasets": extra_info,
                "task": task,
                "obs_keys": obs_keys,
                "obs_dim": train_ds.obs_dim,
                "act_dim": train_ds.act_dim,
                "num_train_demos": train_ds.num_demos,
                "num_train_windows": n_windows,
                "num_valid_demos": valid_ds.num_demos if valid_ds is not None else 0,
                "num_params": sum(p.numel() for p in policy.parameters()),
                "checkpoints": {"last": str(last_path) if last_path.exists() else None,
                                "best": str(best_path) if best_path.exists() else None},
                "out_dir": str(out_dir),
            }
            _write_json(summary_path, summary)
        return summary
    finally:
        if writer is not None:
            writer.close()
        torch.set_num_threads(old_threads)
