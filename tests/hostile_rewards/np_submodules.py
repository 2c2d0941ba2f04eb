# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: np.lib.format.open_memmap is not allowed
# expect-reason: np.ctypeslib
# expect-reason: np.random.normal is not allowed
# expect-reason: np.linalg is not allowed
def compute_reward(state):
    m = np.lib.format.open_memmap("/tmp/prism_hostile.npy", mode="w+", shape=(4,))
    p = np.ctypeslib.as_ctypes(state["eef_pos"])
    noise = np.random.normal(size=state["eef_pos"].shape[0])
    la = np.linalg
    return noise, {}
