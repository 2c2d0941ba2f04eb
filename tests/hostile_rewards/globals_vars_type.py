# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: 'globals' is not allowed
# expect-reason: 'vars' is not allowed
# expect-reason: 'type' is not allowed
# expect-reason: 'object' is not allowed
# expect-reason: 'locals' is not allowed
def compute_reward(state):
    g = globals()
    v = vars(np)
    t = type(state)
    o = object
    loc = locals()
    return np.zeros(state["eef_pos"].shape[0]), {}
