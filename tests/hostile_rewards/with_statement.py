# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: with statement is not allowed
def compute_reward(state):
    with np.errstate(all="ignore"):
        r = 1.0 / state["cube_height"]
    return r, {}
