# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: 'print' is not allowed
# expect-reason: 'breakpoint' is not allowed
# expect-reason: 'input' is not allowed
# expect-reason: 'memoryview' is not allowed
def compute_reward(state):
    print("hello")
    breakpoint()
    input()
    memoryview(b"")
    return state["cube_height"], {}
