# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: runtime
# expect-reason: component names must be non-empty printable strings
def compute_reward(state):
    return state["cube_height"], {1: state["cube_height"]}
