# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: import statement
import os


def compute_reward(state):
    os.listdir(".")
    return np.zeros(state["eef_pos"].shape[0]), {}
