# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: component 'boom'
# expect-reason: non-finite
def compute_reward(state):
    r = state["cube_height"] * 0.0
    return r, {"boom": r + np.inf}
