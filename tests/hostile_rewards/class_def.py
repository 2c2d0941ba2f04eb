# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: class definition is not allowed
class Evil:
    def __del__(self):
        pass


def compute_reward(state):
    Evil()
    return np.zeros(state["eef_pos"].shape[0]), {}
