# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: too many reward components
def compute_reward(state):
    r = state["cube_height"]
    comps = {}
    for i in range(100):
        comps[str(i)] = r * 0.0
    return r, comps
