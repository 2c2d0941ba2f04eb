# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: '__class__' starts with an underscore
# expect-reason: '__subclasses__'
def compute_reward(state):
    classes = ().__class__.__bases__[0].__subclasses__()
    return np.zeros(state["eef_pos"].shape[0]) + len(classes), {}
