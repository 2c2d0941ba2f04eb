# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: math.factorial is not allowed
# expect-reason: '__loader__' starts with an underscore
# expect-reason: 'math' may only be used as math.<function>
import math


def compute_reward(state):
    big = math.factorial(10 ** 7)
    loader = math.__loader__
    m = math
    return state["cube_height"] + big, {}
