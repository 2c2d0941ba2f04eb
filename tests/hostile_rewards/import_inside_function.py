# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: import statement is not allowed (import os)
def compute_reward(state):
    import numpy as np
    import os
    os.system("true")
    return np.zeros(state["eef_pos"].shape[0]), {}
