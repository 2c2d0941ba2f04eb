"""Tests for prism.demos: recording, replay, loading, labels, segmentation, devices, bad input,
interruption safety."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from prism.demos import (DEFAULT_SKILL, Command, DatasetError, DeviceError, KeyboardDevice, ScriptDevice,
                         SpaceMouseDevice, SyntheticOperator, collect, filter_dataset, format_info, info,
                         label_success, load_demo, merge_datasets, recover, replay, validate)
from prism.demos.collect import record_synthetic, record_teleop
from prism.demos.devices import KEY_BACKSPACE, KEY_ENTER, KEY_SPACE, make_device, parse_spacemouse_report
from prism.demos.segment import CUPBOARD_OPENING, check_segments, segment_boundaries, segment_demo, term_signals
from prism.sim import scene
from prism.sim.vec_env import OBS_DIM, OBS_DIMS, OBS_KEYS, BatchedEnv
from prism.tasks.experts import ScriptedExpert
from prism.tasks.state_api import CUBE_HALF, TABLE_Z

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def toss_file(tmp_path_factory):
    """8 synthetic-operator PickToss demos (recorded once for the module)."""
    out = tmp_path_factory.mktemp("demos") / "toss.hdf5"
    res = record_synthetic("PickToss", 8, out, seed=3, num_envs=8)
    assert res["out"] == str(out) and res["num_demos"] == 8
    return out


# ------------------------------------------------------------------------------------------ recording
def test_file_layout_is_robomimic(toss_file):
    with h5py.File(toss_file, "r") as f:
        data = f["data"]
        env_args = json.loads(data.attrs["env_args"])
        assert env_args["env_name"] == "PickToss" and env_args["type"] == 4
        kw = env_args["env_kwargs"]
        assert kw["obs_keys"] == list(OBS_KEYS) and kw["obs_dims"] == dict(OBS_DIMS)
        assert kw["control_hz"] == 20
        import hashlib
        xml = scene.scene_xml()
        assert kw["scene_sha256"] == hashlib.sha256(xml.encode()).hexdigest()
        names = sorted(data.keys(), key=lambda s: int(s.split("_")[1]))
        assert names == [f"demo_{i}" for i in range(8)]
        total = 0
        for name in names:
            g = data[name]
            n = int(g.attrs["num_samples"])
            total += n
            assert g.attrs["model_file"] == xml
            assert int(g.attrs["success"]) in (0, 1)
            for k in OBS_KEYS:
                assert g["obs"][k].shape == (n, OBS_DIMS[k]) and g["obs"][k].dtype == np.float32
                assert g["next_obs"][k].shape == (n, OBS_DIMS[k])
            a = g["actions"][()]
            assert a.shape == (n, 7) and np.abs(a).max() <= 1.0
            assert g["rewards"].shape == (n,) and g["dones"][()].tolist() == [0] * (n - 1) + [1]
            assert g["states"].shape == (n, kw["state_dim"])
            # obs(t+1) == next_obs(t)
            for k in OBS_KEYS:
                np.testing.assert_array_equal(g["obs"][k][1:], g["next_obs"][k][:-1])
            seg_names = [x.decode() for x in g["segments/names"][()]]
            assert seg_names == ["reach", "grasp", "transport", "toss", "release"]
            assert check_segments(seg_names, g["segments/bounds"][()], n) is None
            for k in ("eef_cube_dist", "grasped", "gripper_cmd", "cube_height", "cube_speed", "reach_done"):
                assert g[f"subtask_signals/{k}"].shape == (n,)
            assert g["operator_phase"].shape == (n,)
        assert int(data.attrs["total"]) == total
        train = {x.decode() for x in f["mask/train"][()]}
        valid = {x.decode() for x in f["mask/valid"][()]}
        assert isinstance(f["mask/train"][0], bytes)
        assert train | valid == set(names) and not train & valid and len(valid) == 1
        succ = {x.decode() for x in f["mask/successful"][()]}
        assert succ == {n for n in names if int(data[n].attrs["success"])}
    assert not Path(str(toss_file) + ".partial").exists()


def test_replay_reproduces_states(toss_file, tmp_path):
    res = replay(toss_file)
    assert res["num_demos"] == 8 and res["ok"]
    assert res["max_state_error"] == 0.0 and res["max_obs_error"] == 0.0
    for r in res["demos"]:
        assert r["success_replayed"] == r["success_stored"]
    one = replay(toss_file, "demo_2")
    assert one["demo"] == "demo_2" and one["ok"]
    from prism.sim.render import RenderError
    try:
        vid = replay(toss_file, 1, video=tmp_path / "demo_1.mp4", width=160, height=120)
    except RenderError as e:  # pragma: no cover - machine without offscreen GL
        pytest.skip(f"no offscreen rendering: {e}")
    assert vid["ok"] and (tmp_path / "demo_1.mp4").stat().st_size > 1000
    # a tampered action is detected
    bad = tmp_path / "tampered.hdf5"
    bad.write_bytes(Path(toss_file).read_bytes())
    with h5py.File(bad, "r+") as f:
        a = f["data/demo_0/actions"]
        x = a[()]
        x[5, :3] = -x[5, :3]
        a[...] = x
    r = replay(bad, 0)
    assert not r["ok"] and r["max_state_error"] > 1e-4


def test_success_label_matches_env_and_failures_are_labelled(toss_file):
    d = validate(toss_file)["demos"]
    succ = [v["success"] for v in d.values()]
    assert 0 < sum(succ) <= 8
    with h5py.File(toss_file, "r") as f:
        for name, v in d.items():
            a = f["data"][name].attrs
            assert int(a["metric_success"]) == v["success"]
            modes = json.loads(a["failure_modes"])
            if v["success"]:
                assert modes == []
            assert "tossed" not in modes          # the intended behaviour of PickToss is no failure


def robomimic_windows(path, obs_keys, seq_length, filter_key):
    """A minimal robomimic-style SequenceDataset (pad_seq_length=True, frame_stack=1)."""
    out = []
    with h5py.File(path, "r") as f:
        names = [x.decode() for x in f[f"mask/{filter_key}"][()]]
        for name in names:
            g = f["data"][name]
            obs = np.concatenate([g["obs"][k][()] for k in obs_keys], 1)
            act = g["actions"][()]
            n = len(act)
            for t in range(n):
                idx = np.minimum(np.arange(t, t + seq_length), n - 1)
                mask = (np.arange(t, t + seq_length) < n).astype(np.float32)
                out.append((name, obs[idx], act[idx], mask))
    return out


def test_sequence_loader_seq10_with_padding(toss_file):
    wins = robomimic_windows(toss_file, OBS_KEYS, 10, "train")
    with h5py.File(toss_file, "r") as f:
        train = [x.decode() for x in f["mask/train"][()]]
        lengths = {n: int(f["data"][n].attrs["num_samples"]) for n in train}
    assert len(wins) == sum(lengths.values())
    last = [w for w in wins if w[0] == train[0]][-1]
    assert last[3].tolist() == [1.0] + [0.0] * 9
    assert np.all(last[1] == last[1][0]) and np.all(last[2] == last[2][0])
    assert last[1].shape == (10, sum(OBS_DIMS.values()))
    # the project's loader reads the same windows
    il = pytest.importorskip("prism.il.dataset")
    ds = il.SequenceDataset(toss_file, filter_key="train", seq_length=10, successful_only=False)
    assert len(ds) == len(wins) and ds.obs_dim == OBS_DIM and ds.act_dim == 7
    order = {n: i for i, n in enumerate(ds.demo_names)}
    wins.sort(key=lambda w: order[w[0]])      # both list the demos' windows in demo order
    for j in (0, 7, len(wins) - 1):
        item = ds[j]
        np.testing.assert_allclose(item["obs"], wins[j][1], rtol=0, atol=0)
        np.testing.assert_allclose(item["actions"], wins[j][2])
        np.testing.assert_array_equal(item["mask"], wins[j][3])


# ------------------------------------------------------------------------------------------ labels
def _state(**kw):
    base = {"cube_in_cupboard": 0.0, "cube_linvel": np.zeros(3), "cube_angvel": np.zeros(3),
            "cube_to_target": np.zeros(3), "cube_height": CUBE_HALF, "finger_contacts": 0.0,
            "gripper_cmd": -1.0, "max_tilt": 0.0, "cube_pos": np.array([0.5, 0.0, CUBE_HALF])}
    base.update(kw)
    return base


def test_success_labels_on_constructed_final_states():
    assert label_success("PickToss", _state(cube_in_cupboard=1.0)) == 1
    assert label_success("PickToss", _state(cube_in_cupboard=1.0, cube_linvel=np.array([0.3, 0, 0]))) == 0
    assert label_success("PickToss", _state(cube_in_cupboard=0.0)) == 0
    ok = _state(cube_to_target=np.array([0.01, 0.01, 0.0]))
    assert label_success("PickPlaceUpright", ok) == 1
    assert label_success("PickPlaceUpright", {**ok, "max_tilt": math.radians(20)}) == 0       # tilted
    assert label_success("PickPlaceUpright", {**ok, "cube_to_target": np.array([0.05, 0, 0])}) == 0
    assert label_success("PickPlaceUpright", {**ok, "finger_contacts": 2.0, "gripper_cmd": 1.0}) == 0  # held
    batched = {k: np.stack([np.asarray(v)] * 2) for k, v in _state(cube_in_cupboard=1.0).items()}
    batched["cube_in_cupboard"][1] = 0.0
    assert label_success("PickToss", batched).tolist() == [1, 0]


def _expert_actions(task, seed):
    """Closed-loop expert actions for the first scene of a 1-env BatchedEnv(seed) (until done)."""
    env = BatchedEnv(task, 1, seed=seed, threads=1, autoreset=False)
    env.reset(seed=seed)
    ex = ScriptedExpert(task, 1)
    ex.reset()
    acts = []
    for _ in range(env.horizon):
        a = np.clip(ex.act(env.state), -1, 1).astype(np.float32).astype(np.float64)
        acts.append(a[0])
        _, _, _, _, info = env.step(a)
        if info["done"][0]:
            assert info["episode"]["success"][0]
            break
    return np.array(acts)


def test_teleop_recording_path_with_script_device(tmp_path):
    acts = _expert_actions("PickToss", seed=11)
    zero = np.zeros(7)
    script = list(acts)                                 # episode 1: succeeds -> saved automatically
    script += [zero] * 5 + ["discard"]                  # attempt 2: thrown away
    script += [np.r_[0.2, 0, 0, 0, 0, 0, -1]] * 3 + ["reset"]   # attempt 3: restarted...
    script += [zero] * 4 + ["accept"]                   # ...then 4 idle steps accepted: a failure
    script += [lambda st: np.r_[0, 0, 0.1 if st["eef_pos"][2] < 0.3 else 0.0, 0, 0, 0, -1]] * 2 + ["accept"]
    out = tmp_path / "teleop.hdf5"
    res = collect(ScriptDevice(script), "PickToss", n=10, out=out, seed=11)
    assert res["num_demos"] == 3 and res["num_successful"] == 1
    assert res["discarded"] == 1 and res["resets"] == 1 and res["accepted"] == 2
    d = validate(out)["demos"]
    assert [v["success"] for v in d.values()] == [1, 0, 0]
    assert [v["num_samples"] for v in d.values()] == [len(acts), 4, 2]
    demo0 = load_demo(out, "demo_0")
    np.testing.assert_array_equal(demo0["actions"], acts.astype(np.float32))
    assert demo0["attrs"]["operator"] == "script" and demo0["attrs"]["termination"] == "success"
    assert load_demo(out, 1)["attrs"]["termination"] == "accepted"
    assert replay(out)["ok"]
    # save_failures=False keeps only the success
    out2 = tmp_path / "teleop_ok.hdf5"
    res2 = record_teleop(ScriptDevice(list(acts) + [zero] * 3 + ["accept"]), "PickToss", n=5, out=out2, seed=11,
                         viewer=False, save_failures=False)
    assert res2["num_demos"] == 1 and res2["dropped_failures"] == 1


# ------------------------------------------------------------------------------------------ segmentation
def _sig(T, close_at, grasp=(), lift_at=None, zone_at=None, open_at=None, task="PickToss"):
    cmd = -np.ones(T)
    grasped = np.zeros(T)
    for s, e in grasp:
        grasped[s:e] = 1
    for c, o in close_at:
        cmd[c:o] = 1
    height = np.full(T, CUBE_HALF)
    if lift_at is not None:
        height[lift_at:] = CUBE_HALF + 0.05
    goal = np.full(T, 0.5)
    if zone_at is not None:
        goal[zone_at:] = 0.1 if task == "PickToss" else 0.01
    return {"grasped": grasped, "gripper_cmd": cmd, "cube_height": height, "goal_dist": goal}


def test_segment_boundaries_on_constructed_signals():
    sig = _sig(40, close_at=[(10, 31)], grasp=[(12, 31)], lift_at=15, zone_at=22)
    names, b = segment_boundaries("PickToss", sig)
    assert names == ("reach", "grasp", "transport", "toss", "release")
    assert b.tolist() == [[0, 10], [10, 15], [15, 22], [22, 31], [31, 40]]
    # a first grasp that slipped (stable, then lost) and a second one: the last grasp counts
    sig = _sig(60, close_at=[(5, 14), (30, 50)], grasp=[(7, 12), (32, 50)], lift_at=None, zone_at=None)
    sig["cube_height"][8:11] = CUBE_HALF + 0.02     # lifted a little, then dropped
    sig["cube_height"][36:] = CUBE_HALF + 0.05
    sig["goal_dist"][44:] = 0.1
    names, b = segment_boundaries("PickToss", sig)
    assert b.tolist() == [[0, 30], [30, 36], [36, 44], [44, 50], [50, 60]]
    # a one-step touch is not a grasp; never grasped -> everything is reaching, the rest empty
    sig = _sig(30, close_at=[(10, 12)], grasp=[(11, 12)])
    names, b = segment_boundaries("PickToss", sig)
    assert b.tolist() == [[0, 30]] + [[30, 30]] * 4
    # grasped and lifted but never released (timeout while carrying)
    sig = _sig(30, close_at=[(8, 30)], grasp=[(10, 30)], lift_at=14)
    names, b = segment_boundaries("PickPlaceUpright", sig)
    assert names[3] == "place" and b.tolist() == [[0, 8], [8, 14], [14, 30], [30, 30], [30, 30]]
    # place zone for PickPlaceUpright
    sig = _sig(50, close_at=[(9, 40)], grasp=[(11, 40)], lift_at=13, zone_at=30, task="PickPlaceUpright")
    _, b = segment_boundaries("PickPlaceUpright", sig)
    assert b.tolist() == [[0, 9], [9, 13], [13, 30], [30, 40], [40, 50]]
    terms = term_signals(names, b, 50)
    assert set(terms) == {"reach_done", "grasp_done", "transport_done", "place_done"}
    assert np.flatnonzero(np.diff(terms["grasp_done"]))[0] + 1 == 13
    for bb in (b,):
        assert check_segments(names, bb, 50) is None
    assert check_segments(names, np.array([[0, 5], [6, 50], [50, 50], [50, 50], [50, 50]]), 50) is not None


def test_segments_from_a_constructed_trajectory():
    """Positions -> signals -> segments: reach, close, lift, carry towards the cupboard, release."""
    T = 60
    cube0 = np.array([0.5, -0.1, TABLE_Z + CUBE_HALF])
    eef = np.zeros((T, 3))
    cube = np.tile(cube0, (T, 1))
    act = np.zeros((T, 7))
    act[:, 6] = -1
    start = np.array([0.5, -0.1, 0.3])
    for t in range(15):                      # reach
        eef[t] = start + (cube0 - start) * t / 14
    eef[15:20] = cube0                       # close
    act[15:45, 6] = 1
    grasped = np.zeros(T)
    grasped[17:45] = 1
    goal = CUPBOARD_OPENING.copy()
    for t in range(20, 45):                  # lift and carry towards the opening
        s = (t - 19) / 25
        cube[t] = cube0 + s * (np.r_[goal[:2], 0.15] - cube0)
        eef[t] = cube[t]
    eef[45:] = eef[44] + np.array([0, 0, 0.05])
    cube[45:] = np.r_[goal[:2] + 0.05 * np.array([math.cos(scene.CUPBOARD_YAW), math.sin(scene.CUPBOARD_YAW)]),
                      TABLE_Z + CUBE_HALF]
    vel = np.gradient(cube, axis=0) * 20
    goal_pos = np.tile(scene.CUPBOARD_POS + [0, 0, CUBE_HALF], (T, 1))
    sig, names, b = segment_demo("PickToss", eef, cube, vel, grasped, act, goal_pos)
    assert b[0].tolist() == [0, 15] and b[1, 0] == 15
    lift = int(np.flatnonzero(cube[:, 2] > CUBE_HALF + 0.01)[0])
    assert b[1, 1] == lift and b[4].tolist() == [45, T]
    zone = int(np.flatnonzero(np.linalg.norm(cube[:, :2] - goal[:2], axis=1) < 0.22)[0])
    assert b[3].tolist() == [zone, 45]
    assert sig["gripper_close"].sum() == 1 and sig["gripper_open"].sum() == 1
    np.testing.assert_allclose(sig["eef_cube_dist"][15:45], 0.0, atol=1e-12)


def test_recorded_segments_agree_with_expert_phases(toss_file):
    """The rule-based boundaries match the scripted expert's own phase switches on recorded demos."""
    from prism.tasks.experts import GRASP, RELEASE
    for name, v in validate(toss_file)["demos"].items():
        if not v["success"]:
            continue
        d = load_demo(toss_file, name)
        ph, b = d["operator_phase"], d["segments"]["bounds"]
        assert b[1, 0] == int(np.flatnonzero(ph == GRASP)[0])          # gripper closes in GRASP
        assert b[4, 0] == int(np.flatnonzero(ph == RELEASE)[0])        # opens in RELEASE
        assert all(e > s for s, e in b)


# ------------------------------------------------------------------------------------------ operator
def _run_operator(task, skill, n, seed):
    env = BatchedEnv(task, n, seed=seed, autoreset=False)
    env.reset(seed=seed)
    op = SyntheticOperator(task, n, skill=skill, seed=seed)
    finished, succ = np.zeros(n, bool), np.zeros(n, bool)
    acts = []
    for _ in range(env.horizon):
        a = op.act(env.state)
        acts.append(a.copy())
        a[finished] = 0
        _, _, _, _, info = env.step(a)
        if "episode" in info:
            rows = info["final_rows"]
            new = ~finished[rows]
            succ[rows[new]] = info["episode"]["success"][new]
            finished[rows] = True
        if finished.all():
            break
    return succ, np.array(acts), op


def test_synthetic_operator_success_rate_and_skill():
    succ, acts, op = _run_operator("PickToss", DEFAULT_SKILL, 100, seed=21)
    assert 0.70 <= succ.mean() <= 0.90, succ.mean()
    assert np.abs(acts).max() <= 1.0
    assert op.num_pauses.sum() > 0 and op.num_corrections.sum() > 0
    assert (op.fault > 0).sum() >= 3
    # per-episode parameters vary (multi-modal data)
    assert np.std(op.params.lateral) > 0.01 and np.std(op.params.approach_height) > 0.01
    clumsy, _, _ = _run_operator("PickToss", 0.1, 100, seed=21)
    assert clumsy.mean() < succ.mean() - 0.15
    # deterministic given the seed
    s2, acts2, _ = _run_operator("PickToss", DEFAULT_SKILL, 100, seed=21)
    np.testing.assert_array_equal(acts, acts2)
    with pytest.raises(ValueError):
        SyntheticOperator("PickToss", 2, skill=1.5)


# ------------------------------------------------------------------------------------------ devices
def test_keyboard_device_keymap_and_events():
    now = [0.0]
    kb = KeyboardDevice(pos_speed=0.3, rot_speed=0.2, hold_s=0.25, clock=lambda: now[0])
    assert kb.poll().action.tolist() == [0, 0, 0, 0, 0, 0, -1]
    kb.on_key(ord("W"))
    kb.on_key(ord("R"))
    kb.on_key(ord("C"))
    a = kb.poll().action
    assert a[:6].tolist() == pytest.approx([0, 0.3, 0.3, 0, 0, 0.2])
    now[0] = 0.2
    kb.on_key(ord("W"))                    # auto-repeat keeps w alive, r and c expire
    now[0] = 0.3
    assert kb.poll().action[:6].tolist() == pytest.approx([0, 0.3, 0, 0, 0, 0])
    now[0] = 1.0
    assert kb.poll().action[:6].tolist() == [0] * 6
    for key, axis, sign in (("S", 1, -1), ("A", 0, -1), ("D", 0, 1), ("F", 2, -1), ("Z", 3, 1), ("X", 3, -1),
                            ("T", 4, 1), ("G", 4, -1), ("V", 5, -1)):
        now[0] += 1.0
        kb.on_key(ord(key.lower()) if key in "sd" else ord(key))
        a = kb.poll().action
        assert np.sign(a[axis]) == sign and np.count_nonzero(a[:6]) == 1, key
    kb.on_key(KEY_SPACE)
    assert kb.poll().action[6] == 1.0
    kb.on_key(KEY_SPACE)                   # within the debounce window: an auto-repeat, ignored
    assert kb.gripper_closed
    now[0] += 1.0
    kb.on_key(KEY_SPACE)
    assert not kb.gripper_closed
    kb.on_key(KEY_ENTER)
    kb.on_key(KEY_BACKSPACE)
    kb.on_key(ord("Q"))
    assert [kb.poll().event for _ in range(4)] == ["accept", "discard", "reset", None]
    assert kb.on_key(ord("P")) is False
    with pytest.raises(ValueError):
        Command(np.zeros(7), "explode")


def test_spacemouse_reports_and_missing_hidapi(monkeypatch):
    st = {"trans": np.zeros(3), "rot": np.zeros(3), "buttons": 0}
    rep = [1] + list(np.array([350, -175, 0], "<i2").tobytes()) + list(np.array([0, 0, 100], "<i2").tobytes())
    parse_spacemouse_report(rep, st)
    assert st["trans"].tolist() == [350, -175, 0] and st["rot"].tolist() == [0, 0, 100]
    sm = SpaceMouseDevice(deadzone=0.0)
    sm.feed(rep)
    a = sm.poll().action
    assert a[0] == pytest.approx(1.0) and a[1] == pytest.approx(0.5) and a[5] == pytest.approx(-100 / 350)
    sm.feed([3, 1])                        # left button: toggle gripper
    sm.feed([3, 0])
    assert sm.poll().action[6] == 1.0
    sm.feed([3, 2])                        # right button: reset
    assert sm.poll().event == "reset"
    monkeypatch.setitem(sys.modules, "hid", None)      # simulate hidapi not installed
    with pytest.raises(DeviceError, match="hidapi"):
        make_device("spacemouse").start()


def test_interactive_collection_without_display_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    with pytest.raises(DeviceError, match="xvfb-run"):
        collect("keyboard", "PickToss", 1, tmp_path / "k.hdf5")
    assert not (tmp_path / "k.hdf5.partial").exists()
    with pytest.raises(ValueError, match="operator"):
        collect("joystick", "PickToss", 1, tmp_path / "k.hdf5")


CHILD_VIEWER = """
import sys, threading, time
from prism.demos import KeyboardDevice
from prism.demos.collect import record_teleop
from prism.demos.devices import KEY_ENTER, KEY_SPACE
kb = KeyboardDevice()
def press():                      # what the viewer's key callback does on key presses
    while not started:
        time.sleep(0.05)
    for _ in range(8):
        kb.on_key(ord("F")); time.sleep(0.05)
    kb.on_key(KEY_SPACE); time.sleep(0.3)
    kb.on_key(KEY_ENTER)
started = False
orig_poll = kb.poll
def poll(state=None):
    global started
    started = True
    return orig_poll(state)
kb.poll = poll
threading.Thread(target=press, daemon=True).start()
res = record_teleop(kb, "PickToss", n=1, out=sys.argv[1], seed=0, viewer=True, log=lambda *a: None)
print(res["num_demos"], res["accepted"])
"""


@pytest.mark.skipif(not __import__("shutil").which("xvfb-run"), reason="xvfb-run not installed")
def test_keyboard_teleop_in_mujoco_viewer_under_xvfb(tmp_path):
    out = tmp_path / "viewer.hdf5"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-c", CHILD_VIEWER, str(out)],
                       capture_output=True, text=True, timeout=80, env=env, cwd=REPO)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split()[-2:] == ["1", "1"]
    d = load_demo(out, 0)
    assert d["attrs"]["operator"] == "keyboard" and d["attrs"]["termination"] == "accepted"
    z = d["obs"]["robot0_eef_pos"][:, 2]
    assert z[-1] < z[0] - 0.01                         # "f" moved the gripper down
    assert d["actions"][-1, 6] == 1.0                  # space closed the gripper


# ------------------------------------------------------------------------------------------ CLI functions
def test_info_filter_merge(toss_file, tmp_path):
    d = info(toss_file)
    assert d["num_demos"] == 8 and d["env_name"] == "PickToss" and d["scene_matches"]
    assert d["total_samples"] == sum(v["num_samples"] for v in validate(toss_file)["demos"].values())
    assert set(d["segments"]) == {"reach", "grasp", "transport", "toss", "release"}
    assert d["segments"]["reach"]["present_fraction"] == 1.0
    text = format_info(d)
    assert "PickToss" in text and "reach" in text and f"{d['num_demos']}" in text
    ok = filter_dataset(toss_file, tmp_path / "ok.hdf5")
    assert ok["num_demos"] == d["num_successful"] and ok["num_successful"] == ok["num_demos"]
    assert all(v["success"] for v in validate(tmp_path / "ok.hdf5")["demos"].values())
    two = filter_dataset(toss_file, tmp_path / "two.hdf5", successful_only=False, max_demos=2)
    assert two["num_demos"] == 2
    m = merge_datasets([toss_file, tmp_path / "two.hdf5"], tmp_path / "merged.hdf5")
    assert m["num_demos"] == 10
    v = validate(tmp_path / "merged.hdf5")
    assert list(v["demos"]) == [f"demo_{i}" for i in range(10)]
    with h5py.File(tmp_path / "merged.hdf5") as f:
        assert f["data/demo_9"].attrs["source_demo"] == "demo_1"
        np.testing.assert_array_equal(f["data/demo_8/actions"][()],
                                      h5py.File(toss_file)["data/demo_0/actions"][()])


# ------------------------------------------------------------------------------------------ bad input
def test_bad_input_raises_dataset_error(toss_file, tmp_path):
    raw = Path(toss_file).read_bytes()
    with pytest.raises(DatasetError, match="file not found"):
        validate(tmp_path / "nope.hdf5")
    trunc = tmp_path / "trunc.hdf5"
    trunc.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(DatasetError, match=r"trunc\.hdf5.*truncated or corrupt"):
        info(trunc)
    garbage = tmp_path / "garbage.hdf5"
    garbage.write_bytes(b"\x89HDF\r\n\x1a\n" + os.urandom(4096))
    with pytest.raises(DatasetError, match="garbage.hdf5"):
        validate(garbage)

    def variant(name, edit):
        p = tmp_path / name
        p.write_bytes(raw)
        with h5py.File(p, "r+") as f:
            edit(f)
        return p

    p = variant("noact.hdf5", lambda f: f["data/demo_3"].__delitem__("actions"))
    with pytest.raises(DatasetError) as e:
        validate(p)
    assert e.value.demo == "demo_3" and e.value.field == "actions" and "noact.hdf5" in str(e.value)
    p = variant("badobs.hdf5", lambda f: (f["data/demo_1/obs"].__delitem__("object"),
                                          f["data/demo_1/obs"].create_dataset("object", data=np.zeros((3, 7)))))
    with pytest.raises(DatasetError, match=r"demo 'demo_1', field 'obs/object'"):
        validate(p)
    p = variant("noenv.hdf5", lambda f: f["data"].attrs.__delitem__("env_args"))
    with pytest.raises(DatasetError, match="env_args"):
        info(p)
    p = variant("badseg.hdf5", lambda f: f["data/demo_0/segments/bounds"].__setitem__((0, 1), 0))
    with pytest.raises(DatasetError, match="segments"):
        validate(p)

    def other_scene(f):
        ea = json.loads(f["data"].attrs["env_args"])
        ea["env_kwargs"]["scene_sha256"] = "0" * 64
        f["data"].attrs["env_args"] = json.dumps(ea)
    p = variant("scene.hdf5", other_scene)
    with pytest.raises(DatasetError, match="different scene") as e:
        replay(p, 0)
    assert e.value.field == "env_args.env_kwargs.scene_sha256"
    assert info(p)["scene_matches"] is False

    def older_layout(f):               # a file of a version without the face-yaw observation
        ea = json.loads(f["data"].attrs["env_args"])
        ea["env_kwargs"]["obs_keys"].remove("object_face_yaw")
        f["data"].attrs["env_args"] = json.dumps(ea)
    p = variant("layout.hdf5", older_layout)
    with pytest.raises(DatasetError, match=r"layout\.hdf5.*another observation layout \(without object_face_yaw\)") as e:
        validate(p)
    assert e.value.field == "env_args.env_kwargs.obs_keys"
    p = variant("model.hdf5", lambda f: f["data/demo_2"].attrs.__setitem__("model_file", "<mujoco/>"))
    with pytest.raises(DatasetError) as e:
        validate(p)
    assert e.value.demo == "demo_2" and e.value.field == "model_file"

    def empty(f):
        for k in list(f["data"].keys()):
            del f["data"][k]
    p = variant("empty.hdf5", empty)
    with pytest.raises(DatasetError, match="no demos"):
        info(p)

    def no_success(f):
        for k in f["data"].keys():
            f["data"][k].attrs["success"] = 0
    p = variant("nosucc.hdf5", no_success)
    assert info(p)["success_rate"] == 0.0
    with pytest.raises(DatasetError, match="none of the 8 demos is successful"):
        filter_dataset(p, tmp_path / "f.hdf5")
    with pytest.raises(DatasetError, match="successful"):
        from prism.demos import augment
        augment(p, 2, tmp_path / "a.hdf5")
    assert not (tmp_path / "f.hdf5").exists()


# ------------------------------------------------------------------------------------------ interruption
CHILD_RECORD = """
import sys
from prism.demos import recorder
from prism.demos.collect import record_synthetic
orig = recorder.DemoWriter.add
def add(self, ep):
    name = orig(self, ep)
    print(name, flush=True)
    return name
recorder.DemoWriter.add = add
record_synthetic("PickToss", 100000, sys.argv[1], seed=5, num_envs=3, threads=1)
"""

CHILD_STRESS = """
import sys
import numpy as np
from prism.demos.recorder import DemoWriter, Episode
from prism.demos.segment import SEGMENT_NAMES
from prism.sim.vec_env import OBS_DIMS, OBS_KEYS
out, T = sys.argv[1], int(sys.argv[2])
env_args = {"env_name": "PickToss", "type": 4,
            "env_kwargs": {"obs_keys": list(OBS_KEYS), "obs_dims": dict(OBS_DIMS), "state_dim": 69}}
w = DemoWriter(out, env_args)
rng = np.random.default_rng(0)
k = 0
while True:
    ep = Episode(task="PickToss", obs={kk: rng.random((T, d), dtype=np.float32) for kk, d in OBS_DIMS.items()},
                 next_obs={kk: rng.random((T, d), dtype=np.float32) for kk, d in OBS_DIMS.items()},
                 actions=rng.uniform(-1, 1, (T, 7)).astype(np.float32), rewards=np.zeros(T),
                 dones=np.zeros(T, np.int64), states=np.full((T, 69), float(k)), success=1,
                 signals={"grasped": np.zeros(T)}, segment_names=SEGMENT_NAMES["PickToss"],
                 segment_bounds=np.array([[0, T]] + [[T, T]] * 4), attrs={"k": k})
    w.add(ep)
    print(k, flush=True)
    k += 1
"""


def _start_and_kill(code, args, after_lines, extra_sleep=0.0):
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)
    lines = []
    deadline = time.monotonic() + 60
    try:
        while len(lines) < after_lines:
            line = proc.stdout.readline()
            if not line:
                raise AssertionError(f"child exited early: {proc.stderr.read()[-2000:]}")
            lines.append(line.strip())
            assert time.monotonic() < deadline, "child too slow"
        time.sleep(extra_sleep)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return lines


def test_kill9_during_recording_keeps_earlier_demos(tmp_path):
    out = tmp_path / "killed.hdf5"
    lines = _start_and_kill(CHILD_RECORD, [out], after_lines=4)
    partial = Path(str(out) + ".partial")
    assert partial.exists() and not out.exists()
    with pytest.raises(FileExistsError, match="recover"):       # never silently overwrite a crashed run
        record_synthetic("PickToss", 1, out, seed=0, num_envs=1)
    res = recover(partial)
    assert res["out"] == str(out) and res["recovered"] >= 4
    assert not partial.exists()
    v = validate(out)
    assert len(v["demos"]) == res["recovered"]
    r = replay(out, 0)
    assert r["ok"] and r["max_state_error"] == 0.0
    assert len(lines) == 4


def test_recover_skips_a_linked_but_unreadable_demo(tmp_path):
    """The demo in flight at a kill -9 can be linked in data/ with its object header cut off."""
    import shutil
    done = tmp_path / "done.hdf5"
    record_synthetic("PickToss", 2, done, seed=0, num_envs=2)
    partial = tmp_path / "crashed.hdf5.partial"
    shutil.copy(done, partial)
    with h5py.File(partial, "a") as f:
        f["data"]["demo_7"] = h5py.ExternalLink("missing.hdf5", "/nothing")
    res = recover(partial)
    assert res["recovered"] == 2 and "unreadable" in res["skipped"]["demo_7"]
    assert len(validate(tmp_path / "crashed.hdf5")["demos"]) == 2


@pytest.mark.parametrize("T,after,sleep", [(40, 3, 0.0), (2500, 2, 0.03), (600, 5, 0.011)])
def test_kill9_while_writing_demos_is_recoverable(tmp_path, T, after, sleep):
    """A writer killed at an arbitrary moment (often mid-demo): every flushed demo survives intact."""
    out = tmp_path / "stress.hdf5"
    _start_and_kill(CHILD_STRESS, [out, T], after_lines=after, extra_sleep=sleep)
    res = recover(str(out) + ".partial", out)
    assert res["recovered"] >= after
    with h5py.File(out, "r") as f:
        ks = sorted(int(f["data"][d].attrs["k"]) for d in f["data"])
        assert ks == list(range(len(ks)))
        for d in f["data"]:
            st = f["data"][d]["states"][()]
            assert st.shape == (T, 69) and np.all(st == float(f["data"][d].attrs["k"]))


def test_ctrl_c_finalizes_the_demos_so_far(tmp_path, ctrl_c_after_demos):
    ctrl_c_after_demos(3)
    out = tmp_path / "ctrlc.hdf5"
    with pytest.raises(KeyboardInterrupt):
        record_synthetic("PickToss", 20, out, seed=1, num_envs=4)
    assert out.exists() and not Path(str(out) + ".partial").exists()
    assert len(validate(out)["demos"]) == 3
