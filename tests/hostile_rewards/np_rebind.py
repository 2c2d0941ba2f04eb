# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: the name 'np' may not be assigned
# expect-reason: a parameter may not be called 'np'
def helper(np):
    return np


def compute_reward(state):
    np = helper(1)
    return state["cube_height"], {}
