# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: timeout
# expect-reason: timed out
def compute_reward(state):
    x = 10 ** (10 ** 9)
    return state["cube_height"] + (x % 7), {}
