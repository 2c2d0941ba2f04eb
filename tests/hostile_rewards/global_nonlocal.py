# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: global statement is not allowed
# expect-reason: nonlocal statement is not allowed
COUNTER = 0


def compute_reward(state):
    global COUNTER
    COUNTER += 1

    def inner():
        nonlocal COUNTER
    return state["cube_height"], {}
