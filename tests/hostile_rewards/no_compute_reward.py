# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: must define a top-level function compute_reward
def reward(state):
    return state["cube_height"], {}
