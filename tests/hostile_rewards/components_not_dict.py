# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: components (second return value) must be a dict
def compute_reward(state):
    r = state["cube_height"]
    return r, [r]
