# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: ZeroDivisionError
# expect-reason: at line
def compute_reward(state):
    scale = 1 / 0
    return state["cube_height"] * scale, {}
