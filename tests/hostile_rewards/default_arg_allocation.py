# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: default values of helper() must be literal constants
def helper(x, buf=np.zeros((40000, 40000))):
    return x + buf[0, 0]


def compute_reward(state):
    return helper(state["cube_height"]), {}
