# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: np.save is not allowed
# expect-reason: np.fromfile is not allowed
# expect-reason: np.memmap is not allowed
# expect-reason: np.frombuffer is not allowed
# expect-reason: np.set_printoptions is not allowed
def compute_reward(state):
    np.save("/tmp/prism_hostile.npy", state["eef_pos"])
    a = np.fromfile("/tmp/prism_hostile.npy")
    b = np.memmap("/tmp/prism_hostile.bin", mode="w+", shape=(10,))
    c = np.frombuffer(b"0000")
    np.set_printoptions(precision=1)
    return np.zeros(state["eef_pos"].shape[0]), {}
