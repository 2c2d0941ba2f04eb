# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: try/except is not allowed
# expect-reason: raise statement is not allowed
def compute_reward(state):
    try:
        r = state["cube_height"] * 2.0
    except Exception:
        raise
    return r, {}
