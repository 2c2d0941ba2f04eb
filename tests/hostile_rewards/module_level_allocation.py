# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: module-level values must be literal constants
BUFFER = np.zeros((40000, 40000))


def compute_reward(state):
    return state["cube_height"] + BUFFER[0, 0], {}
