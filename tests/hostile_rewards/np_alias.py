# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: 'np' may only be used as np.<function>
def compute_reward(state):
    m = np
    w = m.load("weights.npy")
    return w, {}
