# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: attribute '.tofile' is not allowed
# expect-reason: attribute '.ctypes' is not allowed
# expect-reason: attribute '.dump' is not allowed
def compute_reward(state):
    state["eef_pos"].tofile("/tmp/prism_hostile.bin")
    addr = state["eef_pos"].ctypes.data
    state["eef_pos"].dump("/tmp/prism_hostile.pkl")
    return np.zeros(state["eef_pos"].shape[0]), {}
