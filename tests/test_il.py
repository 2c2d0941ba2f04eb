"""Tests for prism.il: robomimic-format SequenceDataset and BC training (train_il)."""
from __future__ import annotations

import csv
import hashlib
import json

import h5py
import numpy as np
import pytest
import torch

import prism.il.train as train_mod
from prism.il import (DatasetError, EmptySplitError, ILConfig, SequenceDataset, TrainingError,
                      dataset_sha256, list_filter_keys, train_il)
from prism.policies import GMMRNNPolicy, load_checkpoint

# env_kwargs order differs from the alphabetical order h5py stores keys in
OBS_KEYS = ["robot0_eef_pos", "cube_pos", "gripper"]
OBS_DIMS = {"robot0_eef_pos": 3, "cube_pos": 3, "gripper": 1}
ACT_DIM = 3


def expert_action(obs: np.ndarray) -> np.ndarray:
    """A smooth function of the current observation (so it is learnable)."""
    eef, cube = obs[:, 0:3], obs[:, 3:6]
    return np.tanh(2.0 * (cube - eef)).astype(np.float32)


def write_dataset(path, lengths=(12, 15, 9, 14, 11, 13), valid=(4, 5), failures=(), seed=0,
                  env_name="PrismLift", extra_demo_attrs=None):
    """Write a small robomimic-layout HDF5 file; returns {demo: flat obs (N, D)}."""
    rng = np.random.default_rng(seed)
    flat = {}
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        total = 0
        for i, n in enumerate(lengths):
            name = f"demo_{i}"
            g = data.create_group(name)
            cube = rng.uniform(-0.5, 0.5, size=3)
            eef = np.zeros((n, 3))
            eef[0] = rng.uniform(-0.5, 0.5, size=3)
            for t in range(1, n):
                eef[t] = eef[t - 1] + 0.3 * (cube - eef[t - 1])
            obs = {"robot0_eef_pos": eef, "cube_pos": np.repeat(cube[None], n, 0),
                   "gripper": np.linspace(0, 1, n)[:, None]}
            fl = np.concatenate([obs[k] for k in OBS_KEYS], 1).astype(np.float32)
            flat[name] = fl
            actions = expert_action(fl)
            for k in OBS_KEYS:
                g.create_dataset(f"obs/{k}", data=obs[k].astype(np.float32))
                g.create_dataset(f"next_obs/{k}", data=obs[k].astype(np.float32))
            g.create_dataset("actions", data=actions)
            g.create_dataset("rewards", data=np.zeros(n, np.float32))
            g.create_dataset("dones", data=np.eye(1, n, n - 1, dtype=np.int64)[0])
            g.create_dataset("states", data=rng.normal(size=(n, 5)).astype(np.float32))
            g.attrs["num_samples"] = n
            g.attrs["success"] = 0 if i in failures else 1
            for k, v in (extra_demo_attrs or {}).get(name, {}).items():
                g.attrs[k] = v
            total += n
        data.attrs["total"] = total
        data.attrs["env_args"] = json.dumps({"env_name": env_name, "type": 1,
                                             "env_kwargs": {"control_freq": 20, "obs_keys": OBS_KEYS}})
        train = [f"demo_{i}" for i in range(len(lengths)) if i not in valid]
        f.create_dataset("mask/train", data=np.array([s.encode() for s in train], dtype="S"))
        f.create_dataset("mask/valid", data=np.array([f"demo_{i}".encode() for i in valid], dtype="S"))
    return flat


@pytest.fixture
def h5file(tmp_path):
    path = tmp_path / "demos.hdf5"
    flat = write_dataset(path, failures=(2,))
    return path, flat


# ---------------------------------------------------------------------------------------------
# dataset
# ---------------------------------------------------------------------------------------------
def test_sequence_dataset_windows_and_padding(h5file):
    path, flat = h5file
    ds = SequenceDataset(path, seq_length=5)
    # train = demos 0,1,2,3 minus the failed demo 2
    assert ds.demo_names == ["demo_0", "demo_1", "demo_3"]
    assert ds.obs_keys == OBS_KEYS and ds.obs_dim == 7 and ds.act_dim == ACT_DIM
    assert ds.env_name == "PrismLift"
    assert len(ds) == 12 + 15 + 14 == ds.num_frames
    # concatenation follows env_kwargs order, not the file's key order
    assert np.array_equal(ds.obs[:12], flat["demo_0"])

    item = ds[0]
    assert item["obs"].dtype == np.float32 and item["obs"].shape == (5, 7)
    assert item["actions"].shape == (5, 3) and item["mask"].shape == (5,)
    assert np.array_equal(item["obs"], flat["demo_0"][:5]) and item["mask"].tolist() == [1] * 5

    # window starting at the 2nd-to-last frame of demo_0: 2 real steps, then the last frame repeated
    item = ds[10]
    assert item["mask"].tolist() == [1, 1, 0, 0, 0]
    assert np.array_equal(item["obs"][:2], flat["demo_0"][10:12])
    for t in range(2, 5):
        assert np.array_equal(item["obs"][t], flat["demo_0"][11])
        assert np.array_equal(item["actions"][t], expert_action(flat["demo_0"])[11])
    # the next window is the start of demo_1: windows never cross demos
    assert np.array_equal(ds[12]["obs"], flat["demo_1"][:5])
    assert np.array_equal(ds[len(ds) - 1]["obs"], np.repeat(flat["demo_3"][-1:], 5, 0))
    assert ds[len(ds) - 1]["mask"].tolist() == [1, 0, 0, 0, 0]

    batch = ds.get_batch([0, 10, 12])
    assert batch["obs"].shape == (3, 5, 7) and batch["obs"].dtype == torch.float32
    assert torch.equal(batch["mask"][1], torch.tensor([1.0, 1, 0, 0, 0]))
    assert np.array_equal(batch["obs"][1].numpy(), item_obs := ds[10]["obs"]) and item_obs.shape == (5, 7)

    all_ds = SequenceDataset(path, seq_length=5, successful_only=False)
    assert all_ds.demo_names == ["demo_0", "demo_1", "demo_2", "demo_3"]
    valid = SequenceDataset(path, filter_key="valid", seq_length=5)
    assert valid.demo_names == ["demo_4", "demo_5"]
    assert SequenceDataset(path, filter_key=None, successful_only=False).num_demos == 6
    assert list_filter_keys(path) == ["train", "valid"]

    # explicit obs_keys are used in the order given
    sub = SequenceDataset(path, obs_keys=["gripper", "cube_pos"], seq_length=2)
    assert sub.obs_dim == 4 and np.array_equal(sub.obs[:12], flat["demo_0"][:, [6, 3, 4, 5]])


def test_obs_stats_and_hash(tmp_path, h5file):
    path, flat = h5file
    ds = SequenceDataset(path)
    frames = np.concatenate([flat[d] for d in ("demo_0", "demo_1", "demo_3")])
    mean, std = ds.obs_stats()
    assert mean.shape == std.shape == (7,)
    assert np.allclose(mean, frames.mean(0), atol=1e-6)
    assert np.allclose(std, np.maximum(frames.std(0), 1e-3), atol=1e-6)
    # a constant dimension gets the 1e-3 floor
    p2 = tmp_path / "one.hdf5"
    write_dataset(p2, lengths=(8,), valid=())
    s2 = SequenceDataset(p2).obs_stats()[1]
    assert s2[3:6].tolist() == pytest.approx([1e-3] * 3)  # cube_pos is constant within a demo
    assert dataset_sha256(path) == hashlib.sha256(path.read_bytes()).hexdigest()


def test_extra_paths(tmp_path, h5file):
    path, _ = h5file
    extra = tmp_path / "extra.hdf5"
    eflat = write_dataset(extra, lengths=(7, 6), valid=(), seed=5)
    ds = SequenceDataset(path, extra_paths=[extra])
    assert ds.demo_names[-2:] == ["extra.hdf5:demo_0", "extra.hdf5:demo_1"]
    assert len(ds) == 12 + 15 + 14 + 7 + 6
    assert np.array_equal(ds.obs[-6:], eflat["demo_1"])


def _modify(path, fn):
    with h5py.File(path, "a") as f:
        fn(f)


def test_dataset_errors(tmp_path, h5file):
    path, _ = h5file

    def err(p, cls=DatasetError, **kw):
        with pytest.raises(cls) as ei:
            SequenceDataset(p, **kw)
        return str(ei.value)

    missing = tmp_path / "nope.hdf5"
    assert str(missing) in err(missing) and "not found" in err(missing)

    text = tmp_path / "text.hdf5"
    text.write_text("hello, not hdf5\n" * 100)
    assert "not a readable HDF5 file" in err(text)

    trunc = tmp_path / "trunc.hdf5"
    trunc.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    msg = err(trunc)
    assert str(trunc) in msg and ("truncated" in msg or "corrupt" in msg)

    nodata = tmp_path / "nodata.hdf5"
    with h5py.File(nodata, "w") as f:
        f.create_group("other")
    assert "missing group 'data'" in err(nodata)

    def copy(name):
        p = tmp_path / name
        p.write_bytes(path.read_bytes())
        return p

    p = copy("noact.hdf5")
    _modify(p, lambda f: f["data/demo_1"].__delitem__("actions"))
    msg = err(p)
    assert str(p) in msg and "demo_1" in msg and "'actions'" in msg

    p = copy("noobs.hdf5")
    _modify(p, lambda f: f["data/demo_3/obs"].__delitem__("cube_pos"))
    msg = err(p)
    assert "demo_3" in msg and "obs/cube_pos" in msg

    def widen(f):
        del f["data/demo_1/obs/gripper"]
        f.create_dataset("data/demo_1/obs/gripper", data=np.zeros((15, 2), np.float32))
    p = copy("dims.hdf5")
    _modify(p, widen)
    msg = err(p)
    assert "inconsistent" in msg and "demo_1" in msg and "obs/gripper" in msg

    def shorten(f):
        del f["data/demo_0/obs/cube_pos"]
        f.create_dataset("data/demo_0/obs/cube_pos", data=np.zeros((5, 3), np.float32))
    p = copy("rows.hdf5")
    _modify(p, shorten)
    assert "demo_0" in err(p) and "rows" in err(p)

    p = copy("nan.hdf5")
    _modify(p, lambda f: f["data/demo_0/actions"].__setitem__((3, 1), np.nan))
    assert "NaN" in err(p)

    assert "mask/test" in err(path, filter_key="test")

    p = copy("emptymask.hdf5")
    def empty(f):
        del f["mask/train"]
        f.create_dataset("mask/train", data=np.array([], dtype="S8"))
    _modify(p, empty)
    assert "no demos" in err(p, cls=EmptySplitError)

    p = copy("ghost.hdf5")
    def ghost(f):
        del f["mask/train"]
        f.create_dataset("mask/train", data=np.array([b"demo_0", b"demo_99"]))
    _modify(p, ghost)
    assert "demo_99" in err(p)

    allfail = tmp_path / "allfail.hdf5"
    write_dataset(allfail, lengths=(5, 6, 7), valid=(), failures=(0, 1, 2))
    msg = err(allfail, cls=EmptySplitError)
    assert "no successful demos" in msg and str(allfail) in msg
    assert SequenceDataset(allfail, successful_only=False).num_demos == 3


# ---------------------------------------------------------------------------------------------
# training
# ---------------------------------------------------------------------------------------------
def small_cfg(**kw) -> ILConfig:
    base = dict(epochs=4, batch_size=16, lr=3e-3, seq_length=5, seed=0, rnn_hidden=24, rnn_layers=1,
                mlp_hidden=(24,), num_modes=3, eval_every_epochs=1, grad_clip=10.0)
    base.update(kw)
    return ILConfig(**base)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_train_overfits_and_writes_outputs(tmp_path, h5file):
    path, flat = h5file
    out = tmp_path / "run"
    summary = train_il(path, out, small_cfg(epochs=100, batch_size=12), progress=False)
    assert summary["status"] == "completed" and summary["epochs_completed"] == 100
    for name in ("last.pt", "best.pt", "metrics.csv", "summary.json", "config.json"):
        assert (out / name).exists(), name
    assert any(p.name.startswith("events.out.tfevents") for p in (out / "tb").iterdir())
    rows = read_csv(out / "metrics.csv")
    assert [int(r["epoch"]) for r in rows] == list(range(1, 101))
    assert rows[0]["eval_success"] == ""  # no evaluate_fn
    train_nll = [float(r["train_nll"]) for r in rows]
    assert train_nll[-1] < train_nll[0] - 3.0
    assert train_nll[-1] < -5.0  # per-step NLL of a 3-D action: a std of ~0.05 or less
    assert summary["best_metric_name"] == "valid_nll"
    assert summary["dataset_sha256"] == dataset_sha256(path)
    # where the time went: the parts are measured and add up to no more than the whole
    split = summary["time_split_s"]
    assert set(split) == {"batch", "gradient_step", "validation", "evaluation", "logs_checkpoints"}
    assert split["gradient_step"] > 0 and split["validation"] > 0 and split["evaluation"] == 0
    assert sum(split.values()) <= summary["wall_s"] + 0.05
    assert summary["grad_steps_per_s_step_only"] >= summary["grad_steps_per_s"] > 0
    assert json.loads((out / "summary.json").read_text())["best_epoch"] == summary["best_epoch"]
    cfg_json = json.loads((out / "config.json").read_text())
    assert cfg_json["obs_keys"] == OBS_KEYS and cfg_json["task"] == "PrismLift"

    policy, meta = load_checkpoint(out / "last.pt", expected_task="PrismLift", expected_obs_dim=7)
    assert meta["epoch"] == 100 and meta["obs_keys"] == OBS_KEYS and "optimizer" in meta
    # normalisation stats of the training frames are in the checkpoint
    mean, std = SequenceDataset(path).obs_stats()
    assert np.allclose(policy.obs_mean.numpy(), mean) and np.allclose(policy.obs_std.numpy(), std)
    # replay a training demo through the recurrent policy: deterministic actions ~ expert actions
    obs = torch.from_numpy(flat["demo_1"])
    state, errs = None, []
    with torch.no_grad():
        for t in range(obs.shape[0]):
            a, _, state = policy.step(obs[t:t + 1], state, mode="mean_of_best")
            errs.append((a[0] - torch.from_numpy(expert_action(flat["demo_1"][t:t + 1])[0])).abs().max())
    # (the first step of a demo is rarer in training: it only starts one window)
    errs = torch.stack(errs)
    assert float(errs.mean()) < 0.06 and float(errs[2:].max()) < 0.1
    best, bmeta = load_checkpoint(out / "best.pt")
    assert bmeta["best_metric_name"] == "valid_nll" and bmeta["epoch"] == summary["best_epoch"]
    valid_nll = [float(r["valid_nll"]) for r in rows]
    assert bmeta["best_metric"] == pytest.approx(min(valid_nll))


def _weights(path):
    return torch.load(path, weights_only=True)["state_dict"]


def _assert_same_weights(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k


def test_resume_matches_uninterrupted(tmp_path, h5file):
    path, _ = h5file

    def noisy_eval(policy):  # consumes the global RNGs: resume must restore them
        return float(torch.rand(())) * 0.5 + float(np.random.rand()) * 0.5

    full = tmp_path / "full"
    train_il(path, full, small_cfg(epochs=4), evaluate_fn=noisy_eval, progress=False)

    part = tmp_path / "part"
    train_il(path, part, small_cfg(epochs=2), evaluate_fn=noisy_eval, progress=False)
    torch.manual_seed(123)  # whatever happens between the runs must not matter
    np.random.seed(123)
    assert torch.load(part / "last.pt", weights_only=True)["epoch"] == 2
    with pytest.raises(TrainingError, match="resume=True"):
        train_il(path, part, small_cfg(epochs=4), progress=False)
    with pytest.raises(TrainingError, match="lr"):
        train_il(path, part, small_cfg(epochs=4, lr=1e-3), progress=False, resume=True)
    summary = train_il(path, part, small_cfg(epochs=4), evaluate_fn=noisy_eval, progress=False, resume=True)
    assert summary["resumed_from_epoch"] == 2 and summary["epochs_completed"] == 4

    _assert_same_weights(_weights(full / "last.pt"), _weights(part / "last.pt"))
    fo = torch.load(full / "last.pt", weights_only=True)["optimizer"]
    po = torch.load(part / "last.pt", weights_only=True)["optimizer"]
    for k in fo["state"]:
        assert torch.equal(fo["state"][k]["exp_avg_sq"], po["state"][k]["exp_avg_sq"])
    rf, rp = read_csv(full / "metrics.csv"), read_csv(part / "metrics.csv")
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    assert strip(rf) == strip(rp) and len(rf) == 4 and rf[3]["eval_success"] != ""
    assert json.loads((full / "summary.json").read_text())["best_epoch"] == summary["best_epoch"]
    _assert_same_weights(_weights(full / "best.pt"), _weights(part / "best.pt"))


def test_keyboard_interrupt_saves_and_resumes_mid_epoch(tmp_path, h5file, monkeypatch):
    path, _ = h5file
    full = tmp_path / "full"
    train_il(path, full, small_cfg(epochs=3), progress=False)

    real = train_mod.masked_nll
    calls = {"n": 0}

    def interrupting(policy, batch):
        calls["n"] += 1
        if calls["n"] == 5:  # epoch 2 (3 batches per epoch), 2nd step
            raise KeyboardInterrupt
        return real(policy, batch)

    out = tmp_path / "run"
    monkeypatch.setattr(train_mod, "masked_nll", interrupting)
    with pytest.raises(KeyboardInterrupt):
        train_il(path, out, small_cfg(epochs=3), progress=False)
    monkeypatch.setattr(train_mod, "masked_nll", real)
    ck = torch.load(out / "last.pt", weights_only=True)
    assert ck["epoch"] == 1 and ck["train_state"]["step_in_epoch"] == 1
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"

    train_il(path, out, small_cfg(epochs=3), progress=False, resume=True)
    _assert_same_weights(_weights(full / "last.pt"), _weights(out / "last.pt"))
    assert [r["train_nll"] for r in read_csv(full / "metrics.csv")] == \
           [r["train_nll"] for r in read_csv(out / "metrics.csv")]


def test_nan_loss_stops_and_keeps_last_good_checkpoint(tmp_path, h5file, monkeypatch):
    path, _ = h5file
    real = train_mod.masked_nll
    calls = {"n": 0}

    def nan_later(policy, batch):
        calls["n"] += 1
        loss = real(policy, batch)
        return loss * float("nan") if calls["n"] == 5 else loss

    monkeypatch.setattr(train_mod, "masked_nll", nan_later)
    out = tmp_path / "run"
    with pytest.raises(TrainingError, match="non-finite training loss.*epoch 2") as ei:
        train_il(path, out, small_cfg(epochs=3), progress=False)
    assert "last.pt" in str(ei.value)
    policy, meta = load_checkpoint(out / "last.pt")
    assert meta["epoch"] == 1
    assert all(torch.isfinite(v).all() for v in policy.parameters())
    # last.pt still holds the epoch-1 weights (best.pt was also written at epoch 1)
    _assert_same_weights(_weights(out / "last.pt"), _weights(out / "best.pt"))
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
    assert len(read_csv(out / "metrics.csv")) == 1


def test_best_checkpoint_by_evaluate_fn(tmp_path, h5file):
    path, _ = h5file
    scores = iter([0.2, 0.8, 0.5])
    seen = []

    def evaluate(policy):
        assert isinstance(policy, GMMRNNPolicy) and not policy.training
        seen.append(policy.training)
        return next(scores)

    out = tmp_path / "run"
    summary = train_il(path, out, small_cfg(epochs=3), evaluate_fn=evaluate, progress=False)
    assert len(seen) == 3
    assert summary["best_metric_name"] == "eval_success" and summary["best_epoch"] == 2
    _, meta = load_checkpoint(out / "best.pt")
    assert meta["epoch"] == 2 and meta["best_metric"] == pytest.approx(0.8)
    assert [r["eval_success"] for r in read_csv(out / "metrics.csv")] == ["0.2", "0.8", "0.5"]

    # eval_every_epochs=2 over 3 epochs: evaluated at epoch 2 and at the final epoch
    calls = []
    train_il(path, tmp_path / "run2", small_cfg(epochs=3, eval_every_epochs=2),
             evaluate_fn=lambda p: calls.append(1) or 0.5, progress=False)
    assert len(calls) == 2


def test_segment_filter_keeps_only_the_named_primitives(small_demos):
    """The BC buffer of personalization imitates only some primitives (e.g. reach + grasp)."""
    import h5py
    full = SequenceDataset(small_demos)
    part = SequenceDataset(small_demos, segments=("reach", "grasp"))
    with h5py.File(small_demos, "r") as f:
        spans = {}
        for name in full.demo_names:
            g = f["data"][name]["segments"]
            names = [x.decode() for x in g["names"][()]]
            b = g["bounds"][()]
            spans[name] = (int(b[names.index("reach")][0]), int(b[names.index("grasp")][1]))
    assert part.demo_names == full.demo_names
    for i, name in enumerate(part.demo_names):
        s, e = spans[name]
        assert part.demo_lengths[i] == e - s < full.demo_lengths[i]
        np.testing.assert_array_equal(part.actions[part.demo_starts[i]:part.demo_starts[i] + e - s],
                                      full.actions[full.demo_starts[i] + s:full.demo_starts[i] + e])
    with pytest.raises(EmptySplitError):
        SequenceDataset(small_demos, segments=("no_such_primitive",))


def test_obs_noise_regularizes_reproducibly_and_resumes(tmp_path, h5file):
    path, _ = h5file
    clean = tmp_path / "clean"
    train_il(path, clean, small_cfg(epochs=2), progress=False)
    noisy_a, noisy_b = tmp_path / "a", tmp_path / "b"
    train_il(path, noisy_a, small_cfg(epochs=2, obs_noise=0.3), progress=False)
    train_il(path, noisy_b, small_cfg(epochs=1, obs_noise=0.3), progress=False)
    train_il(path, noisy_b, small_cfg(epochs=2, obs_noise=0.3), progress=False, resume=True)
    _assert_same_weights(_weights(noisy_a / "last.pt"), _weights(noisy_b / "last.pt"))  # seeded noise
    wa, wc = _weights(noisy_a / "last.pt"), _weights(clean / "last.pt")
    assert any(not torch.equal(wa[k], wc[k]) for k in wa)                              # noise was applied
