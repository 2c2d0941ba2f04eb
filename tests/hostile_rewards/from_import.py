# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: import statement
def compute_reward(state):
    from subprocess import run
    run(["true"])
    return np.zeros(state["eef_pos"].shape[0]), {}
