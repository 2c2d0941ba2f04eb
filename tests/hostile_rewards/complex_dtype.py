# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: real numeric array
def compute_reward(state):
    return state["cube_height"].astype("complex128"), {}
