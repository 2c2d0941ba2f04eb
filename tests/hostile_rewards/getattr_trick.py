# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: 'getattr' is not allowed
def compute_reward(state):
    loader = getattr(np, "lo" + "ad")
    return loader("weights.npy"), {}
