# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: reward must have shape (num_envs,)
def compute_reward(state):
    return state["eef_pos"][:, :2], {}
