# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: np.load is not allowed
def compute_reward(state):
    w = np.load("weights.npy")
    return w[: state["eef_pos"].shape[0]], {}
