# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: must return (reward, components)
def compute_reward(state):
    r = state["cube_height"]
