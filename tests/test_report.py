"""Report videos: rollouts are recorded as physics snapshots and only the episodes kept are rendered."""
import imageio.v2 as imageio
import numpy as np

from prism.report import record_policy_videos
from prism.sim.render import render_snapshot, render_state, snapshot
from prism.sim.vec_env import BatchedEnv


def test_a_snapshot_renders_the_frame_of_its_moment():
    env = BatchedEnv("PickToss", 2, seed=3, threads=1, autoreset=False)
    env.reset(seed=3)
    before = snapshot(env, 1)
    first = render_state(env, 1, width=96, height=72)
    for _ in range(15):
        env.step(np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], (2, 1))[:, : env.single_action_space.shape[0]])
    assert not np.array_equal(render_state(env, 1, width=96, height=72), first)      # the arm moved
    assert np.array_equal(render_snapshot(env, before, width=96, height=72), first)


def test_videos_film_the_whole_episode_at_the_size_asked(tmp_path):
    vids = record_policy_videos("scripted", "PickToss", tmp_path, seed=5, num_envs=2, width=96, height=72)
    assert set(vids) == {"success"}          # the scripted expert succeeds on both
    frames = np.stack([f for f in imageio.get_reader(vids["success"], "ffmpeg")])   # its len() is inf
    assert frames.shape[1:] == (72, 96, 3)
    env = BatchedEnv("PickToss", 2, seed=5, threads=1, autoreset=False)
    assert 10 < len(frames) <= env.horizon + 1
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0    # not one frame repeated
    # every second step (and the last) at half the frame rate: the same episode at real speed
    half = record_policy_videos("scripted", "PickToss", tmp_path / "half", seed=5, num_envs=2, width=96, height=72,
                                frame_skip=2)
    reader = imageio.get_reader(half["success"], "ffmpeg")
    n_half = sum(1 for _ in reader)
    assert n_half == (len(frames) + 1) // 2 + (1 if (len(frames) - 1) % 2 else 0)
    assert reader.get_meta_data()["fps"] == 10


def test_extra_cameras_film_the_same_episode_from_elsewhere(tmp_path):
    vids = record_policy_videos("scripted", "PickToss", tmp_path, seed=5, num_envs=1, width=96, height=72,
                                extra_cameras=("pad",), arm="panda")
    assert set(vids) == {"success", "success_pad"}
    main, pad = ([f for f in imageio.get_reader(vids[k], "ffmpeg")] for k in ("success", "success_pad"))
    assert len(main) == len(pad)                                   # the same moments
    assert np.abs(main[0].astype(int) - pad[0].astype(int)).mean() > 5.0   # from another place


def test_rendering_after_mujoco_was_imported_first_says_why_it_fails():
    """mujoco picks its GL backend when first imported; a script that imports it before prism
    (without MUJOCO_GL) cannot render offscreen, and the error says so instead of blaming Mesa."""
    import os
    import subprocess
    import sys
    code = ("import mujoco, prism\n"
            "from prism.sim.render import render_state\n"
            "from prism.sim.vec_env import BatchedEnv\n"
            "env = BatchedEnv('PickToss', 1, seed=0, threads=1, autoreset=False); env.reset(seed=0)\n"
            "try:\n    render_state(env, 0, width=64, height=48)\n"
            "except Exception as exc:\n    print(type(exc).__name__, exc)\n")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env).stdout
    assert "RenderError" in out and "mujoco was imported before prism" in out, out
