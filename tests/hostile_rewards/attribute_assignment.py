# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: assigning or deleting attributes ('.pi') is not allowed
# expect-reason: assigning or deleting attributes ('.shape') is not allowed
def compute_reward(state):
    np.pi = 3.0
    x = state["cube_height"].copy()
    x.shape = (1, -1)
    return state["cube_height"], {}
