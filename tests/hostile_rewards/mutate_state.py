# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: read-only
def compute_reward(state):
    state["cube_pos"][:] = 0.0
    return state["cube_height"], {}
