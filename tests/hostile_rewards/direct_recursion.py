# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: recursion (compute_reward calls itself) is not allowed
def compute_reward(state):
    return compute_reward(state)
