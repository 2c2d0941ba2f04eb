# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: For statement at module level is not allowed
# expect-reason: Expr statement at module level is not allowed
for i in range(10):
    pass
np.zeros(3)


def compute_reward(state):
    return state["cube_height"], {}
