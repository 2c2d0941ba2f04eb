# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: non-finite
def compute_reward(state):
    z = state["cube_height"] * 0.0
    return z / z, {}
