# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: timeout
# expect-reason: timed out
STEPS = 1000000000000


def compute_reward(state):
    total = 0
    for i in range(STEPS):
        total += i
    return state["cube_height"] + total, {}
