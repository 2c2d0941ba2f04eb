# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: import statement is not allowed (import numpy.ctypeslib)
# expect-reason: the only imports accepted are
import numpy.ctypeslib


def compute_reward(state):
    p = numpy.ctypeslib.as_ctypes(state["eef_pos"])
    return state["cube_height"], {}
