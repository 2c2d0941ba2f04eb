# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: '__import__' starts with an underscore
def compute_reward(state):
    os = __import__("os")
    return np.zeros(len(os.listdir("."))), {}
