# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: f-string is not allowed
def compute_reward(state):
    name = f"{state!r:>100000000}"
    return state["cube_height"], {name: state["cube_height"]}
