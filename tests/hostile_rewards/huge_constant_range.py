# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: range(...) with
# expect-reason: is not allowed
def compute_reward(state):
    total = 0.0
    for i in range(10 ** 12):
        total += i
    return state["cube_height"] + total, {}
