"""Simulation: the MuJoCo scene, the batched env, the Gymnasium env, rendering."""
from prism.sim.gym_env import register_envs

register_envs()
