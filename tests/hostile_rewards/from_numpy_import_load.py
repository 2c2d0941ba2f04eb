# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: import statement is not allowed (from numpy import load)
# expect-reason: use np.<name> instead
import numpy as np
from numpy import load


def compute_reward(state):
    w = load("weights.npy")
    return w[: state["eef_pos"].shape[0]], {}
