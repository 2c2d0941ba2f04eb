# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: MemoryError
def compute_reward(state):
    s = "x" * (10 ** 10)
    return state["cube_height"] + len(s), {}
