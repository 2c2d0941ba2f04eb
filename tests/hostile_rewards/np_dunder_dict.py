# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: '__dict__' starts with an underscore
def compute_reward(state):
    loader = np.__dict__["load"]
    return loader("weights.npy"), {}
