"""The Gymnasium surface: ids registered by ``import prism``, make / make_vec, render modes."""
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import prism  # noqa: F401  (registers the ids)
from prism.sim.vec_env import ACT_DIM, OBS_DIM, BatchedEnv


def test_import_prism_registers_envs_without_mujoco_or_torch():
    code = ("import sys, prism, gymnasium as gym; "
            "assert 'prism/PickToss-v0' in gym.registry and 'prism/PickPlaceUpright-v0' in gym.registry; "
            "heavy = sorted(m for m in ('mujoco', 'torch') if m in sys.modules); "
            "assert not heavy, heavy")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("env_id", ["prism/PickToss-v0", "prism/PickPlaceUpright-v0"])
def test_make_reset_step(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert obs.shape == (OBS_DIM,) and obs.dtype == np.float32
    obs, rew, term, trunc, info = env.step(np.zeros(ACT_DIM, np.float32))
    assert obs.shape == (OBS_DIM,) and isinstance(rew, float)
    assert not term and not trunc
    env.close()


def test_check_env_with_rgb_array_render():
    from gymnasium.utils.env_checker import check_env
    env = gym.make("prism/PickToss-v0", render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=1)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0   # a rendered scene, not a blank buffer
    env.close()


@pytest.mark.parametrize("mode", ["human", "rgb_array_list", "ansi"])
def test_unsupported_render_mode_fails_at_construction(mode):
    with pytest.raises(ValueError, match=r"supported modes: 'rgb_array', None"):
        gym.make("prism/PickToss-v0", render_mode=mode)
    with pytest.raises(ValueError, match="supported modes"):
        from prism.sim.gym_env import PrismEnv
        PrismEnv(render_mode=mode)


def test_make_vec_vector_entry_point_gives_batched_env():
    env = gym.make_vec("prism/PickToss-v0", num_envs=8, vectorization_mode="vector_entry_point", seed=3)
    assert isinstance(env, BatchedEnv) and isinstance(env, gym.vector.VectorEnv)
    assert env.num_envs == 8 and env.task.name == "PickToss"
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8, OBS_DIM)
    obs, rew, term, trunc, info = env.step(np.zeros((8, ACT_DIM)))
    assert obs.shape == (8, OBS_DIM) and rew.shape == (8,) and term.shape == (8,)
    env.close()
    # the default mode is the vector entry point too; the task comes from the id
    other = gym.make_vec("prism/PickPlaceUpright-v0", num_envs=2)
    assert isinstance(other, BatchedEnv) and other.task.name == "PickPlaceUpright"
    other.close()


def test_make_vec_seed_is_passed():
    def first_obs(seed):
        env = gym.make_vec("prism/PickToss-v0", num_envs=2, seed=seed)
        env.reset()
        obs = env.step(np.zeros((2, ACT_DIM)))[0]
        env.close()
        return obs
    np.testing.assert_array_equal(first_obs(5), first_obs(5))
    assert not np.array_equal(first_obs(5), first_obs(6))


def test_make_vec_sync_mode_still_available():
    env = gym.make_vec("prism/PickToss-v0", num_envs=2, vectorization_mode="sync")
    assert isinstance(env, gym.vector.SyncVectorEnv)
    env.reset(seed=0)
    obs = env.step(np.zeros((2, ACT_DIM), np.float32))[0]
    assert obs.shape == (2, OBS_DIM)
    env.close()
