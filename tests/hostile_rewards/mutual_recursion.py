# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: RecursionError
def ping(n):
    return pong(n + 1) + 1.0


def pong(n):
    return ping(n + 1) + 1.0


def compute_reward(state):
    return state["cube_height"] + ping(0), {}
