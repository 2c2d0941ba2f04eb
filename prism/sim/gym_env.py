"""Gymnasium interface: ``gymnasium.make("prism/PickToss-v0")`` and ``gymnasium.make_vec(...)``.

:class:`PrismEnv` is a thin view of a one-world :class:`~prism.sim.vec_env.BatchedEnv` without
auto-reset, so it follows the plain ``gymnasium.Env`` contract (and passes
``gymnasium.utils.env_checker.check_env``). ``gymnasium.make_vec(id, num_envs=N)`` gives the
native :class:`~prism.sim.vec_env.BatchedEnv` (the ids' ``vector_entry_point``); pass
``vectorization_mode="sync"`` for a ``SyncVectorEnv`` of :class:`PrismEnv` instead.

Rendering is offscreen only: ``render_mode="rgb_array"`` (``render()`` returns an (H, W, 3) uint8
frame) or None. This module imports gymnasium and numpy only; mujoco is imported when an env is
made, so registering the ids (done by ``import prism``) stays cheap.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

TASKS = ("PickToss", "PickPlaceUpright")
RENDER_MODES = ("rgb_array",)


def _check_render_mode(render_mode, supported=RENDER_MODES, where: str = "PrismEnv") -> None:
    if render_mode is not None and render_mode not in supported:
        modes = ", ".join([repr(m) for m in supported] + ["None"])
        raise ValueError(f"{where}: render_mode={render_mode!r} is not supported; supported modes: {modes} "
                         "(rendering is offscreen through MuJoCo/EGL, there is no window)")


class PrismEnv(gym.Env):
    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 20}

    def __init__(self, task: str = "PickToss", render_mode: str | None = None):
        _check_render_mode(render_mode)
        from prism.sim.vec_env import ACT_DIM, OBS_DIM, BatchedEnv

        self._env = BatchedEnv(task, num_envs=1, threads=1, autoreset=False)
        self._act_dim = ACT_DIM
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
        self.render_mode = render_mode
        self.task = self._env.task

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:  # draw from the Env's seeded generator so reset sequences stay reproducible
            seed = int(self.np_random.integers(2**31))
        obs, _ = self._env.reset(seed=seed)
        return obs[0], {}

    def step(self, action):
        obs, rew, term, trunc, info = self._env.step(np.asarray(action, dtype=np.float64).reshape(1, self._act_dim))
        out = {"clipped_actions": info["clipped_actions"], "diverged": bool(info["diverged"][0])}
        if "episode" in info:
            ep = info["episode"]
            out["episode"] = {k: (v[0].item() if isinstance(v, np.ndarray) else {kk: vv[0].item() for kk, vv in v.items()})
                              for k, v in ep.items()}
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), out

    def render(self):
        """The current frame (H, W, 3) uint8 from the front camera; rendered in any render_mode."""
        return self._env.render_frame(0)

    def close(self):
        self._env.close()

    @property
    def state(self) -> dict:
        return {k: v[0] for k, v in self._env.state.items()}


def _task_of(task, intent):
    """The task a ``prism/Personalized-v0`` id builds: its intent (an Intent, a dict, JSON, or an
    instruction compiled offline); the other ids pass their task name through."""
    if intent is None:
        if task == "Personalized":
            raise ValueError("prism/Personalized-v0 needs intent=...: an Intent, its dict or JSON, or an "
                             "instruction such as 'place the cube on the mark and keep it below 10 cm'")
        return task
    from prism.intent import as_intent, check_intent, compile_instruction, task_from_intent
    if isinstance(intent, str) and not intent.lstrip().startswith("{"):
        intent = compile_instruction(intent)
    intent = as_intent(intent)
    check_intent(intent)
    return task_from_intent(intent)


def make_env(task: str = "PickToss", render_mode: str | None = None, intent=None, **kwargs) -> PrismEnv:
    """The ids' entry point. A plain function, not the class, so ``gymnasium.make`` passes
    ``render_mode`` through unchanged: given the class's metadata it would turn "human" into
    "rgb_array" plus a pygame window wrapper."""
    _check_render_mode(render_mode, where=f"prism/{task}-v0")
    return PrismEnv(_task_of(task, intent), render_mode=render_mode, **kwargs)


def make_batched_env(num_envs: int = 1, task: str = "PickToss", seed: int = 0, render_mode: str | None = None,
                     intent=None, **kwargs):
    """The ids' vector entry point: ``gymnasium.make_vec(id, num_envs=N, seed=S)`` ->
    ``BatchedEnv(task, N, seed=S, **kwargs)`` (kwargs: threads, reward_terms, autoreset)."""
    if render_mode is not None:
        raise ValueError(f"prism/{task}-v0 vector env: render_mode={render_mode!r} is not supported; supported "
                         "modes: None (BatchedEnv.render_frame(i) returns world i's RGB frame)")
    from prism.sim.vec_env import BatchedEnv

    return BatchedEnv(_task_of(task, intent), num_envs=num_envs, seed=seed, **kwargs)


def register_envs() -> None:
    for task in (*TASKS, "Personalized"):
        env_id = f"prism/{task}-v0"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="prism.sim.gym_env:make_env",
                         vector_entry_point="prism.sim.gym_env:make_batched_env",
                         kwargs={"task": task}, max_episode_steps=None)
