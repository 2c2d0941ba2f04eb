# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: MemoryError
def compute_reward(state):
    big = np.ones((10 ** 6, 10 ** 6))
    return state["cube_height"] + big[0, 0], {}
