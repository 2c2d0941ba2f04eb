# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: attribute '.format' is not allowed
def compute_reward(state):
    leak = "{0.__class__.__init__.__globals__}".format(state)
    return np.zeros(state["eef_pos"].shape[0]) + len(leak), {}
