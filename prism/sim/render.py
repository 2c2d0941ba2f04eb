"""Offscreen rendering (MuJoCo's Renderer through EGL/Mesa), mp4 and png writing.

If no GL backend is configured, EGL is chosen before mujoco creates a context. When EGL is missing
(the Mesa EGL packages: libegl1 and libgl1-mesa-dri on Debian, installed by scripts/setup.sh),
:class:`RenderError` says so instead of a bare GL failure.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

_RENDERERS: dict = {}


from prism.errors import RenderError  # noqa: E402


def _renderer(model, width: int, height: int):
    import mujoco

    key = (id(model), width, height)
    if key not in _RENDERERS:
        try:
            _RENDERERS[key] = (mujoco.Renderer(model, height, width), mujoco.MjData(model))
        except Exception as exc:  # pragma: no cover - depends on the machine's GL stack
            import prism
            if prism.MUJOCO_IMPORTED_FIRST:
                raise RenderError(
                    f"offscreen rendering failed ({exc}): mujoco was imported before prism, so it chose "
                    "its GL backend without MUJOCO_GL=egl; import prism first, or set MUJOCO_GL=egl in "
                    "the environment") from exc
            raise RenderError(
                f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')}: {exc}. "
                "Install Mesa EGL (Debian: apt-get install -y libegl1 libgl1-mesa-dri, or run "
                "scripts/setup.sh) or set MUJOCO_GL=osmesa.") from exc
    return _RENDERERS[key]


def render_state(env, i: int = 0, camera: str | None = None, width: int = 480, height: int = 360) -> np.ndarray:
    """RGB frame (H, W, 3) uint8 of env i of a BatchedEnv in its current state (``camera`` None: the
    scene's default camera, ``scene.CAMERAS``)."""
    return render_snapshot(env, snapshot(env, i), camera, width, height)


def snapshot(env, i: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Env i's physics and control state, enough to render that moment later (a few hundred bytes)."""
    return env._phys[i].copy(), env._ctrl[i].copy()


def render_snapshot(env, snap: tuple[np.ndarray, np.ndarray], camera: str | None = None, width: int = 480,
                    height: int = 360) -> np.ndarray:
    """RGB frame of a :func:`snapshot`: recording snapshots and rendering only the episodes kept
    costs a rollout's rendering once per kept episode, not once per env."""
    import mujoco

    from prism.sim.scene import CAMERAS

    cameras = CAMERAS[env.arm]
    camera = camera or cameras[0]
    if camera not in cameras:
        raise RenderError(f"camera {camera!r} is not in the {env.arm!r} scene; its cameras: {', '.join(cameras)}")
    renderer, data = _renderer(env.model, width, height)
    phys, ctrl = snap
    mujoco.mj_setState(env.model, data, phys, env.phys_spec)
    mujoco.mj_setState(env.model, data, ctrl, env.ctrl_spec)
    mujoco.mj_forward(env.model, data)
    renderer.update_scene(data, camera=camera)
    return renderer.render().copy()


def write_video(frames: list[np.ndarray], path: str | Path, fps: int = 20) -> Path:
    """Write frames to an H.264 mp4 (browser-playable) via imageio-ffmpeg; atomic."""
    import imageio.v2 as imageio

    from prism.io import atomic_path

    # libx264 + yuv420p (imageio's default pixel format) plays in every browser
    with atomic_path(path) as tmp, imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7,
                                                      macro_block_size=8) as w:
        for f in frames:
            w.append_data(f)
    return Path(path)


def write_png(frame: np.ndarray, path: str | Path) -> Path:
    """Write one RGB frame (H, W, 3) uint8 as a PNG (imageio's pillow plugin); atomic."""
    import imageio.v2 as imageio

    from prism.io import atomic_path

    with atomic_path(path) as tmp:
        imageio.imwrite(tmp, np.ascontiguousarray(frame, dtype=np.uint8), format="png")
    return Path(path)
