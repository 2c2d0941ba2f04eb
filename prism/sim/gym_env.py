"""Single-env Gymnasium interface: ``gymnasium.make("prism/PickToss-v0")``.

A thin view of a one-world :class:`BatchedEnv` without auto-reset, so it follows the plain
``gymnasium.Env`` contract (and passes ``gymnasium.utils.env_checker.check_env``).
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from prism.sim.vec_env import ACT_DIM, OBS_DIM, BatchedEnv


class PrismEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, task: str = "PickToss", render_mode: str | None = None):
        self._env = BatchedEnv(task, num_envs=1, threads=1, autoreset=False)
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
        obs, rew, term, trunc, info = self._env.step(np.asarray(action, dtype=np.float64).reshape(1, ACT_DIM))
        out = {"clipped_actions": info["clipped_actions"], "diverged": bool(info["diverged"][0])}
        if "episode" in info:
            ep = info["episode"]
            out["episode"] = {k: (v[0].item() if isinstance(v, np.ndarray) else {kk: vv[0].item() for kk, vv in v.items()})
                              for k, v in ep.items()}
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), out

    def render(self):
        return self._env.render_frame(0)

    @property
    def state(self) -> dict:
        return {k: v[0] for k, v in self._env.state.items()}


def register_envs() -> None:
    for task in ("PickToss", "PickPlaceUpright"):
        env_id = f"prism/{task}-v0"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="prism.sim.gym_env:PrismEnv", kwargs={"task": task},
                         max_episode_steps=None)
