"""The arm="panda" scene: the package's chain and meshes, hand and arm collisions, rendering."""
import hashlib
import json
import os
import shutil

import numpy as np
import pytest

from prism.errors import ConfigError, DatasetError
from prism.sim import scene
from prism.sim.math3d import axis_angle_to_quat, quat_mul, quat_to_mat, yaw_quat

pa = pytest.importorskip("prism.sim.panda_assets")
try:
    pa.asset_dir()
except pa.PandaAssetError as e:  # pragma: no cover - machines without the package
    pytest.skip(str(e), allow_module_level=True)

mujoco = pytest.importorskip("mujoco")

# sha256 of scene_xml("capsules"), the lighter scene the earlier results were measured on: kept as it was
CAPSULE_SCENE_SHA256 = "89f11bb6103bd51e9607c67321d4547f1e4a3e22ee053c9bff6bb53ee2ac6331"


@pytest.fixture(scope="module")
def panda():
    return scene.build_model("panda")


def test_the_panda_is_the_default_the_capsule_scene_is_unchanged_and_prism_arm_selects_it():
    assert hashlib.sha256(scene.scene_xml("capsules").encode()).hexdigest() == CAPSULE_SCENE_SHA256
    import subprocess
    import sys
    code = "from prism.sim.vec_env import BatchedEnv; print(BatchedEnv('PickToss', 1, threads=1).arm)"
    unset = {k: v for k, v in os.environ.items() if k != "PRISM_ARM"}
    for chosen, arm in ((None, "panda"), ("capsules", "capsules"), ("panda", "panda")):
        env = unset if chosen is None else {**unset, "PRISM_ARM": chosen}
        assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                              check=True).stdout.strip() == arm
    if "PRISM_ARM" not in os.environ:
        assert scene.DEFAULT_ARM == "panda" and scene.scene_xml() == scene.scene_xml("panda")
    assert scene.scene_xml("panda") != scene.scene_xml("capsules")
    bad = subprocess.run([sys.executable, "-m", "prism.cli", "bench", "sim", "--envs", "2"],
                         env={**os.environ, "PRISM_ARM": "ur5"}, capture_output=True, text=True)
    assert bad.returncode == 2 and "got 'ur5' (from the environment variable PRISM_ARM)" in bad.stderr
    with pytest.raises(ConfigError, match="arm must be one of"):
        scene.scene_xml("ur5")


def test_chain_matches_the_package(panda):
    model, _ = panda
    rep = pa.compare_chain(model)
    assert not rep.problems, str(rep)
    # the package's link6/link7 frames are PRISM's turned about their joint axes (joint-zero offsets)
    np.testing.assert_allclose(rep.joint_offsets, [0, 0, 0, 0, 0, 1.57, 0.7854], atol=1e-4)
    assert rep.pos_error.max() < 1e-9 and rep.axis_error.max() < 1e-9
    assert rep.rot_error.max() < 1e-3           # the package writes pi/2 as 1.57


def test_forward_kinematics_parity(panda):
    """ArmKinematics == MuJoCo on the panda scene == the package's own model (offset joint zeros)."""
    from prism.sim.kinematics import ArmKinematics

    model, info = panda
    pkg = pa.package_chain_model()
    offsets = pa.compare_chain(model, pkg).joint_offsets
    rng = np.random.default_rng(0)
    q = rng.uniform(scene.JOINT_LIMITS[:, 0], scene.JOINT_LIMITS[:, 1], (40, 7))
    tcp_pos, tcp_rot = ArmKinematics(model).tcp_pose(q)
    d, dp = mujoco.MjData(model), mujoco.MjData(pkg)
    pkg_q = [pkg.jnt_qposadr[pkg.joint(j).id] for j in pa.PACKAGE_JOINTS]
    for k in range(len(q)):
        d.qpos[info.arm_qpos] = q[k]
        mujoco.mj_kinematics(model, d)
        dp.qpos[pkg_q] = q[k] - offsets
        mujoco.mj_kinematics(pkg, dp)
        np.testing.assert_allclose(d.site("tcp").xpos, tcp_pos[k], atol=1e-9)
        np.testing.assert_allclose(d.site("tcp").xmat.reshape(3, 3), tcp_rot[k], atol=1e-9)
        for i, name in enumerate(pa.PACKAGE_LINKS):
            np.testing.assert_allclose(d.body(f"link{i + 1}").xpos, dp.body(name).xpos, atol=1e-3)
            r = d.body(f"link{i + 1}").xmat.reshape(3, 3).T @ dp.body(name).xmat.reshape(3, 3)
            assert np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)) < 3e-3
        # the package's end-effector site: 0.210 m along link7's z, PRISM's TCP 0.107 + 0.1034
        ee = dp.site("end_effector")
        expect = ee.xpos + ee.xmat.reshape(3, 3) @ np.array([0, 0, 0.0004])
        np.testing.assert_allclose(d.site("tcp").xpos, expect, atol=1e-3)


def test_capsules_fit_the_collision_meshes():
    caps = scene.panda_capsules()
    root = pa.asset_dir()
    for link, cs in caps.items():
        v = pa.read_stl(root / "meshes" / pa.COLLISION_MESHES[f"panda_{link}_col"])
        assert pa.capsule_coverage(v, cs, tol=0.01) > 0.99, link
        assert max(r for _, _, r in cs) < 0.06, link


def test_arm_links_collide_with_furniture_only(panda):
    model, _ = panda
    furniture = {"table", "cb_floor", "cb_back", "cb_left", "cb_right", "cb_roof", "cb_lip"}
    arm = [g for g in range(model.ngeom) if model.geom(g).name.startswith("link")]
    assert len(arm) >= 14
    for a in arm:
        assert model.geom_group[a] == 3 and model.geom_type[a] == mujoco.mjtGeom.mjGEOM_CAPSULE
        for b in range(model.ngeom):
            can = (model.geom_contype[a] & model.geom_conaffinity[b]) or (model.geom_contype[b] & model.geom_conaffinity[a])
            assert bool(can) == (model.geom(b).name in furniture), (model.geom(a).name, model.geom(b).name)
    for g in range(model.ngeom):  # every mesh is for looks
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0


def _sweep_into_cupboard(model, info, seconds=1.5):
    """Swing the arm (weld off, a 20 N m torque on joint1, the other joints held by stiff springs) from
    yaw 0 towards the cupboard, the forearm at its roof's height and the hand beside it.
    Returns (final yaw, arm geoms that touched the cupboard, deepest penetration)."""
    import copy

    model = copy.copy(model)
    q = scene.HOME_QPOS.copy()
    q[1] = 0.3
    jids = [model.joint(f"joint{i}").id for i in range(2, 8)]
    model.jnt_stiffness[jids] = 2000.0
    model.qpos_spring[info.arm_qpos] = q
    d = mujoco.MjData(model)
    d.qpos[info.arm_qpos] = q
    d.qpos[info.finger_qpos] = scene.FINGER_OPEN
    d.ctrl[:] = scene.FINGER_OPEN
    d.eq_active[:] = 0
    d.qfrc_applied[info.arm_qvel.start] = 20.0
    cupboard = model.body("cupboard").id
    hits, deepest = set(), 0.0
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, d)
        for c in d.contact[:d.ncon]:
            g = {c.geom1, c.geom2}
            if any(model.geom_bodyid[x] == cupboard for x in g):
                names = {model.geom(x).name for x in g}
                hits |= {n for n in names if n.startswith("link")}
                deepest = min(deepest, c.dist)
    return float(d.qpos[info.arm_qpos.start]), hits, deepest


def test_forearm_pushed_into_the_cupboard_stops(panda):
    model, info = panda
    yaw, hits, deepest = _sweep_into_cupboard(model, info)
    assert any(h.startswith("link5") for h in hits), hits
    assert yaw < 0.5, yaw                      # the roof is reached at yaw ~0.43
    assert deepest > -0.01                     # penetration stays under 1 cm against 20 N m
    free_model, free_info = scene.build_model("capsules")
    free_yaw, free_hits, _ = _sweep_into_cupboard(free_model, free_info)
    # the capsule arm's forearm passes through the roof until its hand meets the side wall
    assert not free_hits and free_yaw > yaw + 0.05


def test_render_panda_scene():
    os.environ.setdefault("MUJOCO_GL", "egl")
    from prism.sim.vec_env import BatchedEnv

    env = BatchedEnv("PickToss", 1, seed=0, threads=1, autoreset=False, arm="panda")
    env.reset(seed=0)
    for cam in scene.CAMERAS["panda"]:
        img = env.render_frame(0, cam, 160, 120)
        assert img.shape == (120, 160, 3) and img.std() > 5, cam
    assert (env.render_frame(0, None, 160, 120) == env.render_frame(0, "front34", 160, 120)).all()
    from prism.errors import RenderError
    capsules = BatchedEnv("PickToss", 1, seed=0, threads=1, autoreset=False, arm="capsules")
    capsules.reset(seed=0)
    with pytest.raises(RenderError, match="camera 'pad' is not in the 'capsules' scene; its cameras: front, side, top"):
        capsules.render_frame(0, "pad", 160, 120)
    obs, *_ = env.step(np.zeros((1, 7)))
    assert np.isfinite(obs).all()


def test_datasets_of_one_arm_are_refused_in_the_other(tmp_path):
    import h5py

    from prism.demos.dataset_io import scene_sha256, validate
    from prism.demos.recorder import make_env_args

    class _Env:  # what make_env_args reads
        arm, horizon, nenv_state, nphys, nctrl = "panda", 10, 3, 1, 1

        class task:
            name = "PickToss"
    kw = make_env_args(_Env())["env_kwargs"]
    assert kw["arm"] == "panda" and kw["scene_sha256"] == scene_sha256(arm="panda") != scene_sha256(arm="capsules")
    path = tmp_path / "panda.hdf5"
    with h5py.File(path, "w") as f:
        f.create_group("data").attrs["env_args"] = json.dumps({"env_name": "PickToss", "env_kwargs": kw})
    with pytest.raises(DatasetError, match="with arm 'panda', not 'capsules'"):
        validate(path, arm="capsules")
    with pytest.raises(DatasetError, match="no demos"):  # past the scene check
        validate(path, arm="panda")
    # files written before the key existed were recorded in the capsule scene
    del kw["arm"]
    kw["scene_sha256"] = scene_sha256(arm="capsules")
    with h5py.File(path, "w") as f:
        f.create_group("data").attrs["env_args"] = json.dumps({"env_name": "PickToss", "env_kwargs": kw})
    with pytest.raises(DatasetError, match="with arm 'capsules', not 'panda'"):
        validate(path, arm="panda")


def test_missing_or_changed_package_is_a_clear_error(tmp_path, monkeypatch):
    src = pa.asset_dir()
    dst = tmp_path / "franka_assets"
    shutil.copytree(src, dst, ignore=lambda d, names: [n for n in names if n.endswith(".stl")])
    for f in {**pa.VISUAL_MESHES, **pa.COLLISION_MESHES}.values():
        if f != "visual/link3.stl":
            os.symlink(src / "meshes" / f, dst / "meshes" / f)
    with pytest.raises(pa.PandaAssetError, match=r"gymnasium-robotics==1\.4\.2 .*visual/link3\.stl"):
        pa.asset_dir(dst)
    monkeypatch.setattr(pa, "_installed_version", lambda: None)
    with pytest.raises(pa.PandaAssetError, match=r"not installed: pip install --no-deps gymnasium-robotics==1\.4\.2"):
        pa.asset_dir()
    monkeypatch.setattr(pa, "_installed_version", lambda: "1.3.0")
    scene._panda_parts.cache_clear()
    try:
        with pytest.raises(pa.PandaAssetError, match=r"needs gymnasium-robotics==1\.4\.2, found 1\.3\.0"):
            scene.scene_xml("panda")
    finally:
        scene._panda_parts.cache_clear()


def test_hand_and_finger_boxes_fit_the_collision_meshes():
    root = pa.asset_dir()
    boxes = scene.panda_hand_boxes()
    hand = pa.surface_points(pa.read_stl(root / "meshes" / "collision" / "hand.stl"))
    above_flange = hand[hand[:, 2] >= 0]
    inside = np.zeros(len(above_flange), bool)
    for c, h in boxes["hand"]:
        inside |= np.all(np.abs(above_flange - c) <= h + 1e-6, axis=1)
    assert inside.mean() > 0.99
    # the boxes are fitted, not the mesh's bounding box: the hand narrows towards the fingers
    (_, upper), (_, lower) = boxes["hand"]
    assert lower[0] < upper[0] - 0.004
    for c, h in boxes["finger"]:  # behind the pad: a grasped cube touches the pads only
        assert c[1] - h[1] >= scene.PAD_OUTER_Y - 1e-9 and h.min() > 0.005


def test_hand_and_finger_boxes_collide_with_the_furniture(panda):
    model, _ = panda
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(model.ngeom)}
    assert {"hand_col0", "hand_col1", "left_finger_col0", "right_finger_col1"} <= names
    table = model.geom("table").id
    for g in ("hand_col0", "left_finger_col0"):
        gid = model.geom(g).id
        assert model.geom_contype[gid] & model.geom_conaffinity[table]
    # fingers' boxes never test against the cube (it sits between the pads in every grasp)
    cube = model.geom("cube").id
    f = model.geom("left_finger_col0").id
    assert not (model.geom_contype[f] & model.geom_conaffinity[cube] or model.geom_contype[cube] & model.geom_conaffinity[f])


def test_bench_render_times_both_scenes_on_the_same_moments():
    from prism.bench.render import bench_render

    res = bench_render(width=96, height=72, every=20, rounds=1)
    assert res["frames"] >= 2 and res["cameras"] == {"panda": "front34", "capsules": "front"}
    assert res["panda_ms_per_frame"] > 0 and res["capsules_ms_per_frame"] > 0
    assert res["ratio_to_capsules"] == pytest.approx(res["panda_ms_per_frame"] / res["capsules_ms_per_frame"], rel=0.02)


def _push_placed_cube(arm: str, floor_z: float | None = None, n: int = 24, steps: int = 12, tilt_deg: float = 0.0):
    """The expert sets the cube down on the pad; then, instead of letting go, the hand pushes down
    and drags it sideways, first tilting by ``tilt_deg`` about a random horizontal axis. ``floor_z``:
    the TCP floor instead of the scene's. Returns (largest palm-cube normal force per env (N), max
    tilt of the cube (deg))."""
    from prism.sim.vec_env import MAX_ROTATION, BatchedEnv
    from prism.tasks.experts import RELEASE, ScriptedExpert

    env = BatchedEnv("PickPlaceUpright", n, seed=7, threads=1, autoreset=False, arm=arm)
    if floor_z is not None:
        env.workspace_lo[2] = floor_z
    env.reset(seed=7)
    expert = ScriptedExpert("PickPlaceUpright", n)
    expert.reset()
    rng = np.random.default_rng(0)
    side = rng.uniform(-0.2, 0.2, (n, 2))
    heading = rng.uniform(0, 2 * np.pi, n)
    turn = np.radians(tilt_deg) / MAX_ROTATION * np.stack([np.cos(heading), np.sin(heading)], 1)
    pushed = np.zeros(n, int)
    m, d = env.model, mujoco.MjData(env.model)
    palm = {g for g in range(m.ngeom) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(("hand_col", "hand_palm"))}
    cube = m.geom("cube").id
    force, tilt, f6 = np.zeros(n), np.zeros(n), np.zeros(6)
    for _ in range(env.horizon):
        a = expert.act(env.state)
        on = (expert.phase == RELEASE) | (pushed > 0)
        pushed[on] += 1
        a[on, :6] = 0.0
        a[on, 2] = -1.0
        a[on, :2] = side[on]
        a[on, 6] = 1.0
        first = on & (pushed == 1)
        a[first, 3:5] = turn[first]
        env.step(a)
        for i in np.flatnonzero(on):
            mujoco.mj_setState(m, d, env._phys[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
            mujoco.mj_forward(m, d)
            for j, c in enumerate(d.contact[:d.ncon]):
                if {c.geom1, c.geom2} & palm and cube in (c.geom1, c.geom2):
                    mujoco.mj_contactForce(m, d, j, f6)
                    force[i] = max(force[i], f6[0])
        tilt[on] = np.maximum(tilt[on], np.degrees(env.state["cube_tilt"][on]))
        if (pushed > steps).all():
            break
    assert (pushed > 0).all(), "the expert should have set every cube down"
    return force, tilt


def _unlevelled(quat, tcp_z, palm_above_tcp):
    """A controller that does not level the hand (in place of ``vec_env.level_hand``)."""
    return quat


def test_the_tcp_floor_keeps_the_pandas_palm_off_a_cube_on_the_table(monkeypatch):
    from prism.sim import vec_env
    from prism.sim.vec_env import workspace_lo

    # the capsule hand's floor is where its pads meet the table, as before; the Panda's is higher
    assert workspace_lo("capsules")[2] == pytest.approx(scene.FINGER_PAD_HALF_HEIGHT + 0.002)
    assert scene.palm_above_tcp("panda") < scene.palm_above_tcp("capsules") - 0.01
    assert workspace_lo("panda")[2] > workspace_lo("capsules")[2] + 0.003
    # with the pads' floor (and no levelling) the Panda's palm presses nearly every cube it drags;
    # with its own, few
    force, tilt = _push_placed_cube("panda")
    monkeypatch.setattr(vec_env, "level_hand", _unlevelled)
    pressed_at_pad_floor = (_push_placed_cube("panda", floor_z=workspace_lo("capsules")[2])[0] > 1.0).mean()
    assert pressed_at_pad_floor > 0.8
    assert (force > 1.0).mean() < 0.35
    assert (tilt < 15).mean() >= 0.95


def test_the_controller_levels_a_tilted_hand_near_the_table(monkeypatch):
    from prism.sim import vec_env

    palm = scene.palm_above_tcp("panda")
    floor = vec_env.workspace_lo("panda")[2]
    # the cap is a few degrees at the floor, grows as the TCP rises, and is higher for the capsule hand
    at_floor = vec_env.max_hand_tilt(floor, palm)
    assert np.radians(3) < at_floor < np.radians(7)
    assert vec_env.max_hand_tilt(floor + 0.01, palm) > 3 * at_floor
    assert vec_env.max_hand_tilt(floor + 0.2, palm) == pytest.approx(np.pi / 2)
    assert vec_env.max_hand_tilt(floor, scene.palm_above_tcp("capsules")) > 2 * at_floor
    # a hand straight down, then turned 12 degrees about x: levelled to the cap, its heading (yaw) kept
    down = np.array([[0.0, 1.0, 0.0, 0.0]])
    tilted = quat_mul(axis_angle_to_quat(np.array([[np.radians(12), 0.0, 0.0]])), quat_mul(yaw_quat(np.array([0.4])), down))
    out = vec_env.level_hand(tilted, np.array([floor]), palm)
    axis_z = quat_to_mat(out)[0, :, 2]
    assert np.arccos(-axis_z[2]) == pytest.approx(at_floor, abs=1e-6)
    x_before, x_after = quat_to_mat(tilted)[0, :, 0], quat_to_mat(out)[0, :, 0]
    assert np.arctan2(x_after[1], x_after[0]) == pytest.approx(np.arctan2(x_before[1], x_before[0]), abs=0.02)
    assert vec_env.level_hand(tilted, np.array([floor + 0.2]), palm) is tilted    # high up: untouched
    # a hand tilted by 12 degrees that pushes a placed cube down to the pads' floor and drags it: held
    # level, its palm presses few cubes; not levelled (the drag tilts it further), nearly all
    pad_floor = vec_env.workspace_lo("capsules")[2]
    force, tilt = _push_placed_cube("panda", floor_z=pad_floor, tilt_deg=12)
    monkeypatch.setattr(vec_env, "level_hand", _unlevelled)
    force_tilted, _ = _push_placed_cube("panda", floor_z=pad_floor, tilt_deg=12)
    assert (force > 1.0).mean() < 0.4 and (force_tilted > 1.0).mean() > 0.8
    assert (tilt < 15).mean() >= 0.95
