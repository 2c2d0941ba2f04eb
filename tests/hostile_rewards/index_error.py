# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: IndexError
def compute_reward(state):
    return state["cube_height"][1000:] + state["eef_pos"][100, 0], {}
