# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: timeout
# expect-reason: timed out
def compute_reward(state):
    total = 0.0
    for i in range(100000):
        for j in range(100000):
            total += 1.0
    return state["cube_height"] + total, {}
