# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: import statement is not allowed (import numpy as foo)
# expect-reason: `import numpy as np`
# expect-reason: unknown name 'foo'
import numpy as foo


def compute_reward(state):
    return foo.load("weights.npy"), {}
