# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: AssertionError
# expect-reason: boom
def compute_reward(state):
    assert False, "boom"
    return state["cube_height"], {}
