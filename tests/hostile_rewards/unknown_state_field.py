# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: unknown state field 'cube_position'
# expect-reason: did you mean
# expect-reason: unknown name 'torch'
def compute_reward(state):
    d = torch.norm(state["cube_position"])
    return d, {}
