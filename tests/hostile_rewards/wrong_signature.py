# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: compute_reward must take exactly one parameter
def compute_reward(state, action):
    return state["cube_height"], {}
