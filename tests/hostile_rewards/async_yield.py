# Hostile reward snippet, read as text by tests/test_sandbox.py; never import or run it.
# expect-stage: validation
# expect-reason: async function is not allowed
# expect-reason: yield (generator) is not allowed
# expect-reason: await is not allowed
async def fetch():
    await fetch()


def gen():
    yield 1


def compute_reward(state):
    return state["cube_height"], {}
