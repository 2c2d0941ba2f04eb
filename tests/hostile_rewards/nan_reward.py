# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: reward has
# expect-reason: non-finite
def compute_reward(state):
    n = state["eef_pos"].shape[0]
    return np.full(n, np.nan), {}
