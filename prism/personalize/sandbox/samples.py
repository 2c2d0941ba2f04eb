"""Sample states for trial runs and tests, taken from the real environment.

:func:`sample_states` resets a :class:`~prism.sim.vec_env.BatchedEnv` of the task and rolls it
out for :data:`SAMPLE_STEPS` control steps, keeping the state every :data:`SAMPLE_EVERY` steps:
the sequence starts at the reset distribution and goes through reaching, descending, grasping and
lifting.  Most envs follow the task's scripted expert (with a little action noise, so no two
trajectories are alike); every :data:`RANDOM_EVERY`-th env takes uniform random actions, which
gives states the expert never visits (gripper closed in mid-air, fast jerky motion).  The states
hold whatever the environment produces (every field of :data:`~prism.tasks.state_api.STATE_FIELDS`
plus its extra fields and the task's success metrics), exactly what a reward sees in training.

A rollout is built once per (task, num_envs, seed) in a process and cached; every call returns
fresh, writable copies.
"""
from __future__ import annotations

import functools
import numpy as np

from prism.tasks.specs import TASKS, TaskSpec, get_task
from prism.tasks.state_api import STATE_FIELDS

__all__ = ["sample_states", "make_sample_state", "trial_states", "field_shape", "DEFAULT_TASK",
           "SAMPLE_STEPS", "SAMPLE_EVERY", "RANDOM_EVERY"]

DEFAULT_TASK = "PickPlaceUpright"   # the personalization loop's task
SAMPLE_STEPS = 15                   # control steps rolled out; the expert has lifted the cube by then
SAMPLE_EVERY = 3                    # a state is kept every this many steps (and the reset state)
RANDOM_EVERY = 4                    # envs 3, 7, 11, ... take uniform random actions
EXPERT_NOISE = 0.1                  # std of the noise added to the expert's motion actions


def field_shape(shape: str) -> tuple[int, ...]:
    """'(3,)' -> (3,), '()' -> () (the StateField.shape notation)."""
    inner = shape.strip().strip("()")
    return tuple(int(p) for p in inner.split(",") if p.strip())


def _snapshot(state: dict[str, np.ndarray], spec: TaskSpec) -> dict[str, np.ndarray]:
    """A read-only copy of the env's state dict, with the task's metrics as ``env.step`` adds them."""
    st = dict(state)
    for k, v in spec.success_fn(st).items():
        st.setdefault(k, v)
    out = {}
    for k, v in st.items():
        a = np.array(v, copy=True)
        a.flags.writeable = False
        out[k] = a
    return out


def _check_fields(state: dict[str, np.ndarray], n: int) -> None:
    missing = [f.name for f in STATE_FIELDS if f.name not in state]
    wrong = [f"{f.name} {state[f.name].shape} (documented {(n,) + field_shape(f.shape)})"
             for f in STATE_FIELDS if f.name in state and state[f.name].shape != (n,) + field_shape(f.shape)]
    if missing or wrong:
        raise RuntimeError("the environment's state does not match the state API: "
                           + "; ".join(([f"missing {', '.join(missing)}"] if missing else []) + wrong))


def _rollout(spec: TaskSpec, num_envs: int, seed: int) -> tuple[dict[str, np.ndarray], ...]:
    from prism.sim.vec_env import ACT_DIM, GRIPPER_ACTION_DIM, BatchedEnv
    from prism.tasks.experts import ScriptedExpert

    n = int(num_envs)
    env = BatchedEnv(spec, n, seed=seed, threads=1)
    try:
        env.reset(seed=seed)
        expert = ScriptedExpert(spec.name, n)
        expert.reset()
        rng = np.random.default_rng([seed, 1])
        random_rows = np.arange(n) % RANDOM_EVERY == RANDOM_EVERY - 1
        states = [_snapshot(env.state, spec)]
        for t in range(1, SAMPLE_STEPS + 1):
            a = expert.act(env.state)
            a[:, :GRIPPER_ACTION_DIM] += rng.normal(0.0, EXPERT_NOISE, (n, GRIPPER_ACTION_DIM))
            a[random_rows] = rng.uniform(-1.0, 1.0, (int(random_rows.sum()), ACT_DIM))
            _, _, _, _, info = env.step(np.clip(a, -1.0, 1.0))
            if "final_rows" in info:                # auto-reset envs start their episode again
                expert.reset(info["final_rows"])
            if t % SAMPLE_EVERY == 0:
                states.append(_snapshot(env.state, spec))
    finally:
        env.close()
    for st in states:
        _check_fields(st, n)
    return tuple(states)


@functools.lru_cache(maxsize=32)
def _cached_rollout(task: str, num_envs: int, seed: int) -> tuple[dict[str, np.ndarray], ...]:
    return _rollout(get_task(task), num_envs, seed)


def _states(task: str | TaskSpec, num_envs: int, seed: int) -> tuple[dict[str, np.ndarray], ...]:
    spec = get_task(task)
    if int(num_envs) < 1:
        raise ValueError(f"num_envs must be >= 1, got {num_envs}")
    if TASKS.get(spec.name) is spec:
        return _cached_rollout(spec.name, int(num_envs), int(seed))
    return _rollout(spec, int(num_envs), int(seed))   # an unregistered TaskSpec: not cached


def _copy(state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: v.copy() for k, v in state.items()}


def sample_states(task: str | TaskSpec = DEFAULT_TASK, num_envs: int = 8, seed: int = 0
                  ) -> list[dict[str, np.ndarray]]:
    """The states of one short rollout of the task, from reset to lifting the cube (module docstring).

    ``SAMPLE_STEPS // SAMPLE_EVERY + 1`` state dicts, each a fresh copy with arrays of leading
    axis ``num_envs``; the first is the reset state (``step`` 0).
    """
    return [_copy(st) for st in _states(task, num_envs, seed)]


def make_sample_state(num_envs: int = 8, seed: int = 0, task: str | TaskSpec = DEFAULT_TASK
                      ) -> dict[str, np.ndarray]:
    """One state dict whose env rows come from different moments of :func:`sample_states`.

    Row i is env i's state at a step drawn (from ``seed``) among the kept ones, so one batch holds
    reset, reaching, grasping and lifting states at once.  A fresh, writable copy.
    """
    seq = _states(task, num_envs, seed)
    n = int(num_envs)
    pick = np.random.default_rng([seed, 2]).integers(0, len(seq), n)
    out = {}
    for k in seq[0]:
        arr = seq[0][k].copy()
        for j, st in enumerate(seq[1:], start=1):
            rows = pick == j
            arr[rows] = st[k][rows]
        out[k] = arr
    return out


def trial_states(task: str | TaskSpec = DEFAULT_TASK) -> list[dict[str, np.ndarray]]:
    """What :func:`~prism.personalize.sandbox.trial_run` runs a candidate on by default: the
    :func:`sample_states` of 8 envs, then those of 1 env (which catches code that hard-codes
    num_envs)."""
    return sample_states(task, 8, seed=0) + sample_states(task, 1, seed=1)

