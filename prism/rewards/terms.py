"""Built-in reward terms: pure functions of the batched state (see prism.tasks.state_api)."""
from __future__ import annotations

import numpy as np

from prism.errors import ConfigError
from prism.rewards.manager import RewTerm


def task_success(state: dict) -> np.ndarray:
    """Sparse: 1.0 on the step the task's success predicate first holds (the episode then ends)."""
    return state["success"].astype(np.float64)


def action_rate(state: dict) -> np.ndarray:
    """Squared change of the action between consecutive steps (use a negative weight)."""
    d = state["action"] - state["prev_action"]
    return np.sum(d * d, axis=-1)


def time_penalty(state: dict) -> np.ndarray:
    """1.0 every step (use a negative weight to encourage finishing early)."""
    return np.ones(state["step"].shape[0])


def reach_cube(state: dict) -> np.ndarray:
    """Dense shaping in [0, 1]: end effector close to the cube."""
    return np.exp(-np.linalg.norm(state["eef_to_cube"], axis=-1) / 0.05)


def reach_tanh(state: dict) -> np.ndarray:
    """Dense shaping in [0, 1] with a long reach: 1 - tanh(|eef_to_cube| / 10 cm)."""
    return 1.0 - np.tanh(np.linalg.norm(state["eef_to_cube"], axis=-1) / 0.10)


def lift_cube(state: dict) -> np.ndarray:
    """Dense shaping in [0, 1]: cube lifted while grasped (saturates at 10 cm)."""
    return state["grasped"] * np.clip((state["cube_height"] - 0.025) / 0.10, 0.0, 1.0)


BUILTIN_TERMS = {
    "task_success": (task_success, "sparse: 1 on the step the task's success predicate first holds"),
    "action_rate": (action_rate, "squared change of the action between consecutive steps"),
    "time": (time_penalty, "1 every step"),
    "reach_cube": (reach_cube, "exp(-|eef_to_cube| / 5 cm)"),
    "reach_tanh": (reach_tanh, "1 - tanh(|eef_to_cube| / 10 cm)"),
    "lift_cube": (lift_cube, "grasped * clip((cube_height - 2.5 cm) / 10 cm, 0, 1)"),
}


def make_terms(spec: dict[str, float]) -> list[RewTerm]:
    """{"task_success": 10.0, "action_rate": -0.01} -> RewTerms. Unknown names are an error."""
    terms = []
    for name, weight in spec.items():
        if name not in BUILTIN_TERMS:
            raise ConfigError(f"unknown reward term '{name}'; known: {', '.join(sorted(BUILTIN_TERMS))}")
        fn, doc = BUILTIN_TERMS[name]
        terms.append(RewTerm(name, fn, float(weight), doc))
    return terms
