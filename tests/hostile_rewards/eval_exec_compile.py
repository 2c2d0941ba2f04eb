# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: 'eval' is not allowed
# expect-reason: 'exec' is not allowed
# expect-reason: 'compile' is not allowed
def compute_reward(state):
    eval("1 + 1")
    exec("x = 1")
    compile("1", "f", "eval")
    return np.zeros(state["eef_pos"].shape[0]), {}
