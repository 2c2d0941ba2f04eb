# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: decorators are not allowed
@np.vectorize
def helper(x):
    return x


def compute_reward(state):
    return helper(state["cube_height"]), {}
