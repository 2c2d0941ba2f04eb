"""Reading, validating, summarizing, filtering, merging and recovering PRISM demo files (HDF5).

Layout (robomimic's, plus PRISM's per-demo extras)::

    data/                         attrs: total (int, all samples), env_args (JSON, see below),
                                         prism_version, date, format ("prism-demos-1")
    data/demo_i/                  attrs: num_samples, model_file (MJCF xml string), success (0/1),
                                         operator, termination, failure_modes (JSON), ...
    data/demo_i/obs/<key>         (N, dim) float32, the observation s_t before action a_t
    data/demo_i/next_obs/<key>    (N, dim) float32, the observation after a_t
    data/demo_i/actions           (N, 7) float32 in [-1, 1]
    data/demo_i/rewards           (N,) float64, the env's reward for a_t
    data/demo_i/dones             (N,) int64, 1 on the last step of the episode
    data/demo_i/states            (N, S) float64, env.get_env_state(i) before a_t
    data/demo_i/segments/names    (k,) byte strings, e.g. b"reach"
    data/demo_i/segments/bounds   (k, 2) int64 [start, end), contiguous, covering [0, N)
    data/demo_i/subtask_signals/<name>   (N,) float32 (see prism.demos.segment)
    data/demo_i/operator_phase    (N,) int8, synthetic operator only: the scripted expert's phase
    mask/train, mask/valid        byte strings (90/10 split), mask/successful, mask/failed

``env_args`` = {"env_name": task, "type": 4 (PRISM; robomimic uses 1 robosuite, 2 gym, 3 iGibson),
"env_kwargs": {"obs_keys", "obs_dims", "control_hz": 20, "scene_sha256", "horizon", "state_dim",
"state_layout", "action_scale"}}.

Every problem raises :class:`DatasetError`, whose message names the file, the demo and the field.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from pathlib import Path
from typing import Iterable

import numpy as np

from prism.errors import ConfigError, DatasetError
from prism.sim.scene import DEFAULT_ARM

try:
    import h5py
except ImportError as _e:  # pragma: no cover
    raise ImportError("prism.demos needs h5py (pip install h5py)") from _e

FORMAT = "prism-demos-1"
ENV_TYPE_PRISM = 4
ACT_DIM = 7
PARTIAL_SUFFIX = ".partial"
VALID_FRACTION = 0.1


# ------------------------------------------------------------------------------------------ basics
def scene_sha256(xml: str | None = None, arm: str = DEFAULT_ARM) -> str:
    """SHA-256 of the scene's MJCF (the current scene with ``arm`` when ``xml`` is None)."""
    if xml is None:
        from prism.sim.scene import scene_xml
        xml = scene_xml(arm)
    return hashlib.sha256(xml.encode("utf-8")).hexdigest()


def recorded_arm(env_kwargs: dict) -> str:
    """The arm a file was recorded with (files without the key predate the key: the capsule arm's)."""
    return str(env_kwargs.get("arm", "capsules"))


def _decode(x) -> str:
    if isinstance(x, (bytes, np.bytes_)):
        return x.decode("utf-8")
    return str(x)


def demo_sort_key(name: str):
    m = re.search(r"(\d+)$", name)
    return (0, int(m.group(1)), name) if m else (1, 0, name)


@contextlib.contextmanager
def open_h5(path, mode: str = "r"):
    """Open an HDF5 file, turning missing/truncated/corrupt files into :class:`DatasetError`."""
    path = Path(path)
    if mode == "r":
        if not path.exists():
            raise DatasetError(path, "file not found")
        if not path.is_file():
            raise DatasetError(path, "not a regular file")
    try:
        f = h5py.File(path, mode)
    except (OSError, ValueError) as e:
        msg = str(e)
        if "unable to lock" in msg.lower() or "file locking" in msg.lower():
            raise DatasetError(path, f"file is locked (is it still being written?): {msg}") from e
        raise DatasetError(path, f"not a readable HDF5 file (truncated or corrupt?): {msg}") from e
    try:
        yield f
    finally:
        with contextlib.suppress(Exception):
            f.close()


def read_env_args(f, path) -> dict:
    if "data" not in f or not isinstance(f["data"], h5py.Group):
        raise DatasetError(path, "missing group 'data' (not a robomimic-layout demo file)", field="data")
    raw = f["data"].attrs.get("env_args")
    if raw is None:
        raise DatasetError(path, "missing attribute data.attrs['env_args']", field="env_args")
    try:
        env_args = json.loads(_decode(raw))
    except (TypeError, ValueError) as e:
        raise DatasetError(path, f"data.attrs['env_args'] is not valid JSON: {e}", field="env_args") from e
    if not isinstance(env_args, dict) or "env_name" not in env_args:
        raise DatasetError(path, "env_args must be a JSON object with 'env_name'", field="env_args")
    kw = env_args.get("env_kwargs")
    if not isinstance(kw, dict) or not kw.get("obs_keys"):
        raise DatasetError(path, "env_args.env_kwargs.obs_keys is missing", field="env_args")
    if not isinstance(kw.get("obs_dims"), dict):
        raise DatasetError(path, "env_args.env_kwargs.obs_dims is missing", field="env_args")
    return env_args


def demo_names(f) -> list[str]:
    return sorted((k for k in f["data"].keys() if isinstance(f["data"][k], h5py.Group)), key=demo_sort_key)


def _read(path, grp, key: str, demo: str, field: str | None = None) -> np.ndarray:
    field = field or key
    if key not in grp:
        raise DatasetError(path, "missing", demo, field)
    ds = grp[key]
    if not isinstance(ds, h5py.Dataset):
        raise DatasetError(path, "not an HDF5 dataset", demo, field)
    try:
        return np.asarray(ds[()])
    except (OSError, ValueError, RuntimeError, KeyError) as e:
        raise DatasetError(path, f"unreadable (truncated or corrupt?): {e}", demo, field) from e


def _attr(path, grp, key: str, demo: str):
    try:
        if key not in grp.attrs:
            raise DatasetError(path, "missing attribute", demo, key)
        return grp.attrs[key]
    except (OSError, RuntimeError) as e:
        raise DatasetError(path, f"unreadable attribute: {e}", demo, key) from e


# ------------------------------------------------------------------------------------------ validation
def check_demo(path, f, name: str, env_kwargs: dict, *, check_scene: bool = True, state_dim: int | None = None,
               deep: bool = True) -> dict:
    """Validate one demo group; returns a small summary (num_samples, success, segments). Raises DatasetError."""
    data = f["data"]
    try:
        g = data[name]
    except (KeyError, OSError, RuntimeError) as e:
        raise DatasetError(path, f"unreadable demo group: {e}", name) from e
    if not isinstance(g, h5py.Group):
        raise DatasetError(path, "not a group", name)
    n = int(np.asarray(_attr(path, g, "num_samples", name)).reshape(-1)[0])
    if n <= 0:
        raise DatasetError(path, f"num_samples={n}: the demo is empty", name, "num_samples")
    success = int(np.asarray(_attr(path, g, "success", name)).reshape(-1)[0])
    if success not in (0, 1):
        raise DatasetError(path, f"success must be 0 or 1, got {success}", name, "success")
    model_file = _decode(_attr(path, g, "model_file", name))
    if check_scene:
        want = env_kwargs.get("scene_sha256") or scene_sha256()
        if scene_sha256(model_file) != want:
            raise DatasetError(path, "model_file differs from the scene this file was recorded on", name, "model_file")
    out = {"num_samples": n, "success": success}
    if not deep:
        return out
    actions = _read(path, g, "actions", name)
    if actions.ndim != 2 or actions.shape != (n, ACT_DIM):
        raise DatasetError(path, f"expected shape ({n}, {ACT_DIM}), got {actions.shape}", name, "actions")
    if not np.isfinite(actions).all():
        raise DatasetError(path, "contains NaN or inf", name, "actions")
    if np.abs(actions).max() > 1.0 + 1e-6:
        raise DatasetError(path, f"actions outside [-1, 1] (max |a| = {np.abs(actions).max():.3f})", name, "actions")
    dims = env_kwargs["obs_dims"]
    for grp_name in ("obs", "next_obs"):
        if grp_name not in g or not isinstance(g[grp_name], h5py.Group):
            raise DatasetError(path, "missing group", name, grp_name)
        for key in env_kwargs["obs_keys"]:
            x = _read(path, g[grp_name], key, name, f"{grp_name}/{key}")
            want = (n, int(dims[key])) if key in dims else None
            if x.ndim != 2 or (want and x.shape != want):
                raise DatasetError(path, f"expected shape {want}, got {x.shape}", name, f"{grp_name}/{key}")
            if not np.isfinite(x).all():
                raise DatasetError(path, "contains NaN or inf", name, f"{grp_name}/{key}")
    for key in ("rewards", "dones"):
        x = _read(path, g, key, name)
        if x.shape != (n,):
            raise DatasetError(path, f"expected shape ({n},), got {x.shape}", name, key)
    states = _read(path, g, "states", name)
    sd = state_dim or env_kwargs.get("state_dim")
    if states.ndim != 2 or states.shape[0] != n or (sd and states.shape[1] != int(sd)):
        raise DatasetError(path, f"expected shape ({n}, {sd or 'S'}), got {states.shape}", name, "states")
    if not np.isfinite(states).all():
        raise DatasetError(path, "contains NaN or inf", name, "states")
    if "segments" not in g:
        raise DatasetError(path, "missing group", name, "segments")
    seg_names = [_decode(x) for x in _read(path, g["segments"], "names", name, "segments/names").reshape(-1)]
    bounds = _read(path, g["segments"], "bounds", name, "segments/bounds")
    from prism.demos.segment import check_segments
    problem = check_segments(seg_names, bounds, n)
    if problem:
        raise DatasetError(path, problem, name, "segments/bounds")
    if "subtask_signals" not in g:
        raise DatasetError(path, "missing group", name, "subtask_signals")
    for key in g["subtask_signals"].keys():
        x = _read(path, g["subtask_signals"], key, name, f"subtask_signals/{key}")
        if x.shape != (n,):
            raise DatasetError(path, f"expected shape ({n},), got {x.shape}", name, f"subtask_signals/{key}")
    out.update(segment_names=seg_names, segment_bounds=bounds.astype(np.int64), state_dim=int(states.shape[1]))
    return out


def validate(path, *, check_scene: bool = True, require_success: bool = False, deep: bool = True,
             names: Iterable[str] | None = None, arm: str | None = DEFAULT_ARM) -> dict:
    """Check the whole file (schema, shapes, scene, segments). Returns {env_args, demos: {name: summary}}.

    Raises DatasetError for a missing/truncated/corrupt file, a wrong schema, a different scene
    (``check_scene``: the current scene with ``arm``; None: with the arm the file names), an empty
    dataset, and -- with ``require_success`` -- a dataset without successes.
    """
    path = Path(path)
    with open_h5(path) as f:
        env_args = read_env_args(f, path)
        kw = env_args["env_kwargs"]
        if check_scene:
            want_arm = recorded_arm(kw) if arm is None else arm
            current = scene_sha256(arm=want_arm)
            stored = kw.get("scene_sha256")
            if stored != current:
                other = f" with arm {recorded_arm(kw)!r}, not {want_arm!r}" if recorded_arm(kw) != want_arm else ""
                raise DatasetError(path, f"recorded on a different scene{other} (scene_sha256 {str(stored)[:12]}... "
                                         f"!= current {current[:12]}...): re-record it for this scene",
                                   field="env_args.env_kwargs.scene_sha256")
            from prism.sim.vec_env import OBS_KEYS
            if list(kw.get("obs_keys") or []) != list(OBS_KEYS):
                missing = [k for k in OBS_KEYS if k not in kw["obs_keys"]]
                raise DatasetError(path, "recorded with another observation layout"
                                         + (f" (without {', '.join(missing)})" if missing else "")
                                         + ": re-record it for this version", field="env_args.env_kwargs.obs_keys")
        all_names = demo_names(f)
        names = all_names if names is None else list(names)
        if not names:
            raise DatasetError(path, "the dataset has no demos (empty)", field="data")
        demos = {}
        state_dim = None
        for name in names:
            s = check_demo(path, f, name, kw, check_scene=check_scene, state_dim=state_dim, deep=deep)
            state_dim = s.get("state_dim", state_dim)
            demos[name] = s
    if require_success and not any(d["success"] for d in demos.values()):
        raise DatasetError(path, f"none of the {len(demos)} demos is successful", field="success")
    return {"path": str(path), "env_args": env_args, "demos": demos}


def load_demo(path, demo) -> dict:
    """All arrays and attributes of one demo (``demo`` is a name like "demo_3" or an index)."""
    path = Path(path)
    with open_h5(path) as f:
        env_args = read_env_args(f, path)
        names = demo_names(f)
        if isinstance(demo, (int, np.integer)):
            if not 0 <= int(demo) < len(names):
                raise DatasetError(path, f"demo index {demo} out of range ({len(names)} demos)")
            demo = names[int(demo)]
        if demo not in names:
            raise DatasetError(path, f"no such demo (have {len(names)}: {', '.join(names[:5])}...)", str(demo))
        kw = env_args["env_kwargs"]
        check_demo(path, f, demo, kw, check_scene=False)
        g = f["data"][demo]
        out = {"name": demo, "env_args": env_args,
               "obs": {k: _read(path, g["obs"], k, demo, f"obs/{k}") for k in kw["obs_keys"]},
               "next_obs": {k: _read(path, g["next_obs"], k, demo, f"next_obs/{k}") for k in kw["obs_keys"]}}
        for k in ("actions", "rewards", "dones", "states"):
            out[k] = _read(path, g, k, demo)
        out["segments"] = {"names": [_decode(x) for x in g["segments/names"][()]],
                           "bounds": np.asarray(g["segments/bounds"][()], np.int64)}
        out["subtask_signals"] = {k: np.asarray(v[()]) for k, v in g["subtask_signals"].items()}
        if "operator_phase" in g:
            out["operator_phase"] = np.asarray(g["operator_phase"][()])
        out["attrs"] = {k: (_decode(v) if isinstance(v, (bytes, str, np.bytes_)) else np.asarray(v).tolist())
                        for k, v in g.attrs.items() if k != "model_file"}
        out["model_file"] = _decode(g.attrs["model_file"])
    return out


# ------------------------------------------------------------------------------------------ writing helpers
def write_masks(f, names: list[str], successes: list[int], seed: int = 0,
                valid_fraction: float = VALID_FRACTION) -> None:
    """(Re)write mask/train, mask/valid (random 90/10 split), mask/successful and mask/failed."""
    if "mask" in f:
        del f["mask"]
    m = f.create_group("mask")
    n = len(names)
    perm = np.random.default_rng(seed).permutation(n)
    n_val = 0 if n < 2 else max(1, int(round(valid_fraction * n)))
    valid = set(perm[:n_val].tolist())
    order = lambda idx: sorted((names[i] for i in idx), key=demo_sort_key)  # noqa: E731
    enc = lambda xs: np.array([x.encode() for x in xs], dtype="S")  # noqa: E731
    m.create_dataset("train", data=enc(order([i for i in range(n) if i not in valid])))
    m.create_dataset("valid", data=enc(order(sorted(valid))))
    m.create_dataset("successful", data=enc(order([i for i in range(n) if successes[i]])))
    m.create_dataset("failed", data=enc(order([i for i in range(n) if not successes[i]])))


def _copy_file_subset(src: Path, out: Path, picks: list[tuple[Path, str]], env_args: dict, seed: int,
                      extra_attrs: dict | None = None) -> dict:
    """Write ``out`` atomically with the demos ``picks`` [(file, demo name)] renumbered demo_0..k-1."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f"{out.name}.{os.getpid()}.tmp")     # not <out>.partial: that may be the source
    names, succ, total = [], [], 0
    try:
        with h5py.File(tmp, "w") as fo:
            data = fo.create_group("data")
            data.attrs["env_args"] = json.dumps(env_args)
            data.attrs["format"] = FORMAT
            for k, v in (extra_attrs or {}).items():
                data.attrs[k] = v
            handles: dict[Path, h5py.File] = {}
            try:
                for p, name in picks:
                    if p not in handles:
                        handles[p] = h5py.File(p, "r")
                    new = f"demo_{len(names)}"
                    fo.copy(handles[p]["data"][name], data, name=new)
                    g = data[new]
                    g.attrs["source_file"] = str(p)
                    g.attrs["source_demo"] = name
                    names.append(new)
                    succ.append(int(np.asarray(g.attrs["success"]).reshape(-1)[0]))
                    total += int(g.attrs["num_samples"])
            finally:
                for h in handles.values():
                    h.close()
            data.attrs["total"] = total
            write_masks(fo, names, succ, seed)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return {"out": str(out), "num_demos": len(names), "num_successful": int(sum(succ)), "total_samples": total}


# ------------------------------------------------------------------------------------------ CLI functions
def info(path) -> dict:
    """Counts, success rate, lengths, failure modes and segment statistics of a demo file.

    Raises DatasetError for unreadable/invalid/empty files; a dataset without successes is reported
    (success_rate 0), not rejected. ``scene_matches`` says whether it was recorded on the current scene.
    """
    path = Path(path)
    v = validate(path, check_scene=False)
    env_args, demos = v["env_args"], v["demos"]
    kw = env_args["env_kwargs"]
    lengths = np.array([d["num_samples"] for d in demos.values()])
    succ = np.array([d["success"] for d in demos.values()])
    seg_stats: dict[str, dict] = {}
    failure_counts: dict[str, int] = {}
    operators: dict[str, int] = {}
    with open_h5(path) as f:
        masks = {k: int(len(f["mask"][k])) for k in f["mask"].keys()} if "mask" in f else {}
        for name in demos:
            a = f["data"][name].attrs
            op = _decode(a.get("operator", "unknown"))
            operators[op] = operators.get(op, 0) + 1
            if "failure_modes" in a and not demos[name]["success"]:
                for m in json.loads(_decode(a["failure_modes"])):
                    failure_counts[m] = failure_counts.get(m, 0) + 1
        data_attrs = {k: _decode(f["data"].attrs[k]) for k in ("format", "prism_version", "date")
                      if k in f["data"].attrs}
    for d in demos.values():
        for sn, (s, e) in zip(d["segment_names"], d["segment_bounds"]):
            st = seg_stats.setdefault(sn, {"lengths": [], "present": 0})
            st["lengths"].append(int(e - s))
            st["present"] += int(e > s)
    segs = {}
    for sn, st in seg_stats.items():
        ls = np.array(st["lengths"])
        nz = ls[ls > 0]
        segs[sn] = {"present_fraction": st["present"] / len(demos),
                    "mean_length": float(nz.mean()) if len(nz) else 0.0,
                    "min_length": int(nz.min()) if len(nz) else 0, "max_length": int(nz.max()) if len(nz) else 0}
    return {
        "path": str(path),
        "env_name": env_args["env_name"],
        "num_demos": int(len(demos)),
        "num_successful": int(succ.sum()),
        "success_rate": float(succ.mean()),
        "total_samples": int(lengths.sum()),
        "length": {"mean": float(lengths.mean()), "min": int(lengths.min()), "max": int(lengths.max()),
                   "median": float(np.median(lengths)),
                   "mean_successful": float(lengths[succ == 1].mean()) if succ.any() else None},
        "masks": masks,
        "operators": operators,
        "failure_modes": failure_counts,
        "segments": segs,
        "obs_keys": list(kw["obs_keys"]),
        "obs_dim": int(sum(int(kw["obs_dims"][k]) for k in kw["obs_keys"])),
        "state_dim": int(next(iter(demos.values()))["state_dim"]),
        "scene_sha256": kw.get("scene_sha256"),
        "scene_matches": kw.get("scene_sha256") == scene_sha256(arm=recorded_arm(kw)),
        "file_size_bytes": int(path.stat().st_size),
        **data_attrs,
    }


def format_info(d: dict) -> str:
    """A text rendering of :func:`info`'s dict."""
    L = d["length"]
    lines = [
        f"{d['path']}",
        f"  task            {d['env_name']}   (scene {'matches' if d['scene_matches'] else 'DIFFERS from'} "
        f"the current one)",
        f"  demos           {d['num_demos']}   successful {d['num_successful']} "
        f"({100 * d['success_rate']:.1f} %)   samples {d['total_samples']}",
        f"  length          mean {L['mean']:.1f}  median {L['median']:.0f}  min {L['min']}  max {L['max']}"
        + (f"   (successful: mean {L['mean_successful']:.1f})" if L["mean_successful"] is not None else ""),
        "  masks           " + ", ".join(f"{k}={v}" for k, v in sorted(d["masks"].items())),
        "  operators       " + ", ".join(f"{k}={v}" for k, v in sorted(d["operators"].items())),
        f"  obs             {d['obs_dim']} dims: {', '.join(d['obs_keys'])}",
    ]
    if d["failure_modes"]:
        lines.append("  failure modes   " + ", ".join(f"{k}={v}" for k, v in sorted(d["failure_modes"].items())))
    lines.append("  segments        present   mean len   min   max")
    for sn, s in d["segments"].items():
        lines.append(f"    {sn:<12}  {100 * s['present_fraction']:6.1f} %   {s['mean_length']:8.1f}  "
                     f"{s['min_length']:4d}  {s['max_length']:4d}")
    return "\n".join(lines)


def filter_dataset(path, out, successful_only: bool = True, max_demos: int | None = None, seed: int = 0) -> dict:
    """Copy (a subset of) the demos of ``path`` into a new file ``out`` (renumbered, new masks)."""
    path = Path(path)
    v = validate(path, check_scene=False, require_success=successful_only)
    names = [n for n, d in v["demos"].items() if d["success"] or not successful_only]
    if max_demos is not None:
        if int(max_demos) < 1:
            raise ConfigError(f"max_demos must be >= 1, got {max_demos}")
        names = names[:int(max_demos)]
    res = _copy_file_subset(path, Path(out), [(path, n) for n in names], v["env_args"], seed)
    res["num_input_demos"] = len(v["demos"])
    return res


def merge_datasets(paths, out, seed: int = 0) -> dict:
    """Concatenate the demos of several files (same task, scene and observation keys) into ``out``."""
    paths = [Path(p) for p in paths]
    if not paths:
        raise ConfigError("merge_datasets needs at least one input file")
    picks, first = [], None
    for p in paths:
        v = validate(p, check_scene=False)
        ea = v["env_args"]
        if first is None:
            first = (p, ea)
        else:
            p0, ea0 = first
            for key, a, b in (("env_name", ea0["env_name"], ea["env_name"]),
                              ("env_kwargs.scene_sha256", ea0["env_kwargs"].get("scene_sha256"),
                               ea["env_kwargs"].get("scene_sha256")),
                              ("env_kwargs.obs_keys", ea0["env_kwargs"]["obs_keys"], ea["env_kwargs"]["obs_keys"])):
                if a != b:
                    raise DatasetError(p, f"cannot merge with {p0}: {key} differs ({b!r} vs {a!r})", field=key)
        picks += [(p, n) for n in v["demos"]]
    return _copy_file_subset(paths[0], Path(out), picks, first[1], seed)


def recover(partial, out=None, seed: int = 0, keep_partial: bool = False) -> dict:
    """Salvage the complete demos of a ``.partial`` file left by an interrupted recording.

    Every demo that validates is copied into ``out`` (default: the partial's name without
    ``.partial``), renumbered, with fresh masks; incomplete ones are listed in ``skipped``. The partial
    file is then deleted (everything recoverable is in ``out``) unless ``keep_partial``.
    """
    partial = Path(partial)
    if out is None:
        out = partial.with_name(partial.name[:-len(PARTIAL_SUFFIX)]) if partial.name.endswith(PARTIAL_SUFFIX) \
            else partial.with_name(partial.name + ".recovered.hdf5")
    out = Path(out)
    if out.resolve() == partial.resolve():
        raise ConfigError("recover: out must differ from the partial file")
    good, skipped = [], {}
    with open_h5(partial) as f:
        env_args = read_env_args(f, partial)
        try:
            keys = list(f["data"].keys())
        except (OSError, RuntimeError, KeyError) as e:
            raise DatasetError(partial, f"cannot list the demos: {e}", field="data") from e
        names = []
        for k in sorted(keys, key=demo_sort_key):
            # the demo being written when the process died can be linked but unreadable
            try:
                if isinstance(f["data"][k], h5py.Group):
                    names.append(k)
            except (OSError, RuntimeError, KeyError) as e:
                skipped[k] = f"unreadable: {e}"
        for name in names:
            try:
                check_demo(partial, f, name, env_args["env_kwargs"], check_scene=False)
                good.append(name)
            except DatasetError as e:
                skipped[name] = e.reason if e.field is None else f"{e.field}: {e.reason}"
    if not good:
        raise DatasetError(partial, f"no complete demos to recover ({len(skipped)} incomplete)")
    res = _copy_file_subset(partial, out, [(partial, n) for n in good], env_args, seed)
    res.update(recovered=len(good), skipped=skipped, partial_removed=not keep_partial)
    if not keep_partial:
        partial.unlink(missing_ok=True)
    return res


__all__ = ["DatasetError", "FORMAT", "ENV_TYPE_PRISM", "scene_sha256", "recorded_arm",
           "open_h5", "read_env_args", "demo_names",
           "check_demo", "validate", "load_demo", "write_masks", "info", "format_info", "filter_dataset",
           "merge_datasets", "recover"]
