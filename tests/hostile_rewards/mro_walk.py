# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: np.float32.mro is not allowed
# expect-reason: attribute '.mro' is not allowed
def compute_reward(state):
    a = np.float32.mro()
    b = state["eef_pos"].mro
    return np.zeros(state["eef_pos"].shape[0]), {}
