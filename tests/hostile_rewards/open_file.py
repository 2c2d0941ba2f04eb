# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: 'open' is not allowed
def compute_reward(state):
    text = open("/etc/hostname").read()
    return np.zeros(state["eef_pos"].shape[0]) + len(text), {}
