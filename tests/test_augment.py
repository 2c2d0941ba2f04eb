"""Tests for prism.demos.augment: pose transforms, interpolation, and MimicGen-style generation."""
from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from prism.demos import DatasetError, augment, bench_demos, load_demo, replay, validate
from prism.demos.augment import interpolate, load_sources, symmetric_yaw_delta, transform_poses
from prism.demos.collect import record_synthetic
from prism.sim.math3d import quat_to_mat, yaw_quat


def test_transform_poses_is_the_relative_object_transform():
    # source object at (0.5, 0, 0) yaw 0; new object at (0.4, 0.2, 0) yawed +90 degrees
    p = np.array([[0.6, 0.0, 0.1], [0.5, 0.1, 0.0]])
    q = np.tile([1.0, 0, 0, 0], (2, 1))
    p2, q2 = transform_poses(p, q, np.array([0.5, 0, 0]), np.array([0.4, 0.2, 0]), math.pi / 2)
    np.testing.assert_allclose(p2, [[0.4, 0.3, 0.1], [0.3, 0.2, 0.0]], atol=1e-12)
    np.testing.assert_allclose(quat_to_mat(q2[0]), quat_to_mat(yaw_quat(np.array(math.pi / 2))), atol=1e-12)
    # the pose relative to the object is preserved: T_obj_new^-1 T_eef_new == T_obj_src^-1 T_eef_src
    rng = np.random.default_rng(0)
    for _ in range(5):
        src_obj, new_obj = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ys, yn = rng.uniform(-math.pi, math.pi, 2)
        eef = rng.uniform(-1, 1, (1, 3))
        R = lambda y: quat_to_mat(yaw_quat(np.array(y)))  # noqa: E731
        p2, _ = transform_poses(eef, np.array([[1.0, 0, 0, 0]]), src_obj, new_obj, yn - ys)
        np.testing.assert_allclose(R(yn).T @ (p2[0] - new_obj), R(ys).T @ (eef[0] - src_obj), atol=1e-12)


def test_symmetric_yaw_and_interpolation():
    for yn, ys in ((0.0, 0.0), (math.pi / 2, 0.0), (3.0, -3.0), (0.7, -0.7), (-2.5, 1.0)):
        d = symmetric_yaw_delta(yn, ys)
        assert -math.pi / 4 - 1e-12 <= d <= math.pi / 4 + 1e-12
        k = (yn - ys - d) / (math.pi / 2)
        assert abs(k - round(k)) < 1e-9          # equivalent by the cube's 4-fold symmetry
    q0 = np.array([1.0, 0, 0, 0])
    q1 = yaw_quat(np.array(0.6))
    p, q = interpolate(np.zeros(3), q0, np.array([0.1, 0, 0]), q1, step=0.03, rot_step=0.15, min_steps=2)
    assert len(p) == 4                              # max(ceil(0.1/0.03)=4, ceil(0.6/0.15)=4, 2)
    np.testing.assert_allclose(p[-1], [0.1, 0, 0])
    np.testing.assert_allclose(quat_to_mat(q[-1]), quat_to_mat(q1), atol=1e-12)
    assert np.all(np.linalg.norm(np.diff(np.vstack([np.zeros(3), p]), axis=0), axis=1) <= 0.03 + 1e-12)
    p, _ = interpolate(np.zeros(3), q0, np.zeros(3), q0, 0.03, 0.15, 0)
    assert len(p) == 0


def _initial_cubes(path):
    with h5py.File(path, "r") as f:
        return {n: f["data"][n]["obs/robot0_eef_pos"][0] + f["data"][n]["obs/object"][0, :3] for n in f["data"]}


@pytest.mark.parametrize("task", ["PickToss", "PickPlaceUpright"])
def test_augment_generates_valid_successful_demos_for_new_poses(tmp_path, task):
    src = tmp_path / "src.hdf5"
    record_synthetic(task, 10, src, seed=4, num_envs=10)
    env_args, sources = load_sources(src)
    assert 1 <= len(sources) <= 10
    assert all(s.subtasks[0][0] == "cube" and s.subtasks[-1][0] == "goal" for s in sources)
    out = tmp_path / "aug.hdf5"
    rep = augment(src, 12, out, seed=9, num_envs=16)
    assert rep["reached_n"] and rep["successes"] == 12
    assert rep["success_rate"] >= 0.7, rep
    assert rep["attempts"] >= rep["successful_attempts"] >= 12
    v = validate(out)
    assert len(v["demos"]) == 12 and all(d["success"] == 1 for d in v["demos"].values())
    # new scenes: every generated demo starts from a cube pose that no source demo had
    src_cubes = np.array(list(_initial_cubes(src).values()))
    for name, c in _initial_cubes(out).items():
        assert np.min(np.linalg.norm(src_cubes[:, :2] - c[:2], axis=1)) > 0.003, name
    with h5py.File(out, "r") as f:
        targets = {tuple(np.round(f["data"][n]["obs/robot0_eef_pos"][0] + f["data"][n]["obs/target_rel" if task == "PickPlaceUpright" else "obs/cupboard_rel"][0], 4))
                   for n in f["data"]}
        src_names = {s.name for s in sources}
        for n in f["data"]:
            g = f["data"][n]
            assert g.attrs["source_demo"] in src_names and int(g.attrs["generated"]) == 1
            assert np.abs(g["actions"][()]).max() <= 1.0
            b = g["segments/bounds"][()]
            assert b[1, 1] > b[1, 0] and b[4, 0] < len(g["actions"])    # grasped, lifted and released
    if task == "PickPlaceUpright":
        assert len(targets) == 12               # a new target pad position for every demo
    # generated demos are real executions: replaying them reproduces the stored states
    r = replay(out, 0)
    assert r["ok"] and r["max_state_error"] == 0.0 and r["success_replayed"] == 1
    d = load_demo(out, 3)
    assert d["attrs"]["operator"] == "augment"


def test_augment_is_deterministic_and_rejects_bad_sources(tmp_path):
    src = tmp_path / "src.hdf5"
    record_synthetic("PickToss", 6, src, seed=2, num_envs=6)
    a = augment(src, 4, tmp_path / "a.hdf5", seed=1, num_envs=8)
    b = augment(src, 4, tmp_path / "b.hdf5", seed=1, num_envs=8)
    assert a["attempts"] == b["attempts"]
    with h5py.File(tmp_path / "a.hdf5") as fa, h5py.File(tmp_path / "b.hdf5") as fb:
        for n in fa["data"]:
            np.testing.assert_array_equal(fa["data"][n]["actions"][()], fb["data"][n]["actions"][()])
    with pytest.raises(DatasetError, match="file not found"):
        augment(tmp_path / "missing.hdf5", 2, tmp_path / "c.hdf5")
    with pytest.raises(ValueError):
        augment(src, 0, tmp_path / "c.hdf5")


def test_bench_demos_reports_both_numbers(tmp_path):
    r = bench_demos(n=10, num_envs=10, augment_n=10, augment_envs=10, workdir=tmp_path)
    assert r["collect"]["num_demos"] == 10 and r["collect"]["time_s"] > 0
    assert r["augment"]["successes"] == 10 and r["augment"]["rate_per_min"] > 0
    assert set(r["augment"]) >= {"success_rate", "rate_per_min", "target_per_min", "ok"}
    assert list(tmp_path.iterdir()) == []       # temporary files are cleaned up


def test_ctrl_c_keeps_the_demos_generated_so_far_and_a_rerun_starts_clean(tmp_path, ctrl_c_after_demos):
    from pathlib import Path

    src = tmp_path / "src.hdf5"
    record_synthetic("PickToss", 4, src, seed=0, num_envs=4, successful_only=True)
    ctrl_c_after_demos(2)
    out = tmp_path / "aug.hdf5"
    with pytest.raises(KeyboardInterrupt):
        augment(src, n=6, out_path=out, seed=0, num_envs=4)
    assert out.exists() and not Path(str(out) + ".partial").exists()
    assert len(validate(out)["demos"]) == 2
    ctrl_c_after_demos(None)
    assert augment(src, n=3, out_path=out, seed=0, num_envs=4)["successes"] == 3   # no partial in the way
    assert len(validate(out)["demos"]) == 3
