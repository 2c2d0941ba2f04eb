# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: while loop is not allowed
def compute_reward(state):
    total = 0.0
    while True:
        total += 1.0
    return np.zeros(state["eef_pos"].shape[0]) + total, {}
