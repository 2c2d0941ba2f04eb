"""Chat messages for the LLM reward author, and extraction of the code from its replies.

:func:`build_messages` turns an :class:`~prism.personalize.types.AuthorRequest` into
``[{"role": "system", ...}, {"role": "user", ...}]``: the system message fixes the role (reward
engineer for a Franka-like arm in MuJoCo), the function signature, the output format and the
sandbox rules; the user message carries the state API, the instruction, the reward terms that
already exist, and whatever the previous iteration produced (best code, reflection, human feedback,
errors).  :func:`extract_code` takes the code back out of a reply.
"""
from __future__ import annotations

import ast
import re

from prism.errors import LLMError
from prism.personalize.types import AuthorRequest
from prism.tasks.state_api import CONTROL_HZ, REWARD_SIGNATURE, state_api_markdown

__all__ = ["NoCodeError", "SYSTEM_PROMPT", "build_messages", "extract_code", "strip_code_blocks",
           "MAX_ERRORS_IN_PROMPT", "MAX_ERROR_CHARS"]

MAX_ERRORS_IN_PROMPT = 8        # at most this many previous errors are quoted
MAX_ERROR_CHARS = 600           # each quoted error is cut to this many characters
MAX_FEEDBACK_CHARS = 6000       # reflection / human feedback are cut to this many characters


class NoCodeError(LLMError, ValueError):
    """A reply contains no usable ``compute_reward`` code."""


SYSTEM_PROMPT = f"""You are a reward engineer for reinforcement learning in simulation. You write reward \
functions that make a policy learn what a person asks for.

The robot is a 7-DoF Franka-like arm with a parallel-jaw gripper, simulated in MuJoCo, on a table \
with a 5 cm cube. It is controlled at {CONTROL_HZ:.0f} Hz with end-effector delta actions and a \
gripper command. The policy is trained with PPO on many environments in parallel, so your function \
receives a batch: every state field has a leading num_envs axis, and you must compute the reward for \
all environments at once with vectorized numpy (no Python loop over environments).

Write exactly this function:

```python
{REWARD_SIGNATURE}
        ...
```

Output format: reply with a short explanation (two or three sentences at most) followed by exactly \
one ```python fenced code block that defines compute_reward (and any helper functions or constants \
it needs). Do not write more than one code block.

Rules (the code runs in a sandbox and is rejected if it breaks them):
- numpy is already available as `np`; do not import anything (no imports at all).
- Use only arithmetic, comparisons, if/else, for loops over small range(...) or arrays, list/dict \
comprehensions, lambdas, helper functions defined in your block, and numpy math functions such as \
np.clip, np.exp, np.tanh, np.sqrt, np.abs, np.minimum, np.maximum, np.where, np.sum, np.linalg.norm, \
np.arccos, np.pi.
- Not allowed: while loops, try/except, raise, with, classes, global/nonlocal, generators (yield), \
f-strings, print, open/eval/exec/getattr/type, names or attributes starting with an underscore, \
np.random, file or network access. Module-level statements may only be function definitions and \
literal constants (numbers, strings, tuples, np.array([...])).
- Read the state only through the documented field names, e.g. state["cube_pos"]; do not modify the \
state arrays.
- Return (reward, components): reward is a float array of shape (num_envs,); components is a dict \
mapping a short descriptive name to a float array of shape (num_envs,), one entry per term, whose \
sum is the reward. The values must be finite (guard divisions and arccos arguments).
- Keep every term bounded and scaled (e.g. 1 - np.tanh(k * distance), np.exp(-d / scale), \
np.clip(...)), weight the terms so the per-step total stays roughly within [-10, 10], and prefer \
dense shaping that guides the arm step by step toward what the instruction asks for."""


def _clip(text: str, limit: int) -> str:
    text = text.strip()
    return text if len(text) <= limit else text[:limit] + " ... [truncated]"


def build_messages(request: AuthorRequest, base_terms_doc: str) -> list[dict]:
    """The chat messages asking for one reward candidate (sample K completions of them for K)."""
    parts: list[str] = [
        state_api_markdown().rstrip(),
        "",
        "# Task instruction",
        "",
        request.instruction.strip() or "(no instruction given)",
        "",
        *(_intent_section(request.intent) if getattr(request, "intent", None) else []),
        "# Existing reward terms",
        "",
        "The environment already computes these terms and adds them to the reward you write; do not "
        "re-implement them. Your terms should express what the instruction asks for beyond them.",
        "",
        base_terms_doc.strip() or "(none)",
    ]
    if request.previous_best_code.strip():
        parts += ["", "# Best reward code so far", "",
                  "The best candidate of the previous iterations:", "",
                  "```python", request.previous_best_code.strip(), "```"]
    if request.reflection.strip():
        parts += ["", "# Training feedback on the best reward so far", "",
                  _clip(request.reflection, MAX_FEEDBACK_CHARS)]
    if request.human_feedback.strip():
        parts += ["", "# Feedback from the person (highest priority)", "",
                  "The person watched the current policy and says:", "",
                  _clip(request.human_feedback, MAX_FEEDBACK_CHARS), "",
                  "Change the reward so that the behaviour follows this feedback."]
    if request.errors:
        shown = request.errors[:MAX_ERRORS_IN_PROMPT]
        parts += ["", "# Errors in previous candidates", "",
                  "These candidates were rejected or failed; avoid the same mistakes:", ""]
        parts += [f"- {_clip(e, MAX_ERROR_CHARS)}" for e in shown]
        if len(request.errors) > len(shown):
            parts.append(f"- ... and {len(request.errors) - len(shown)} more")
    if request.previous_best_code.strip():
        task = ("Write an improved compute_reward: keep what works in the best code so far, and change "
                "what the feedback and errors above point at.")
    else:
        task = "Write compute_reward for the task instruction above."
    parts += ["", "# What to do", "", task + " Reply with a short explanation and exactly one "
              "```python code block."]
    return [{"role": "system", "content": SYSTEM_PROMPT},
            {"role": "user", "content": "\n".join(parts)}]


# ----------------------------------------------------------------------------------------------
# extraction
# ----------------------------------------------------------------------------------------------

_FENCE = re.compile(r"^[ \t]*```[ \t]*([A-Za-z0-9_+.-]*)[^\n]*\n(.*?)(?:^[ \t]*```[ \t]*$|\Z)",
                    re.DOTALL | re.MULTILINE)
_PY_TAGS = {"python", "py", "python3", "py3"}
_DEF = re.compile(r"^def[ \t]+compute_reward[ \t]*\(", re.MULTILINE)
_NUMPY_IMPORT = re.compile(r"^import[ \t]+numpy[ \t]+as[ \t]+np[ \t]*(#.*)?$", re.MULTILINE)


def _blocks(text: str) -> list[tuple[str, str, tuple[int, int]]]:
    return [(m.group(1).lower(), m.group(2), m.span()) for m in _FENCE.finditer(text)]


def _parses(src: str) -> bool:
    try:
        ast.parse(src)
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        return False
    return True


def _bare_code(text: str) -> str | None:
    """The largest run of lines around ``def compute_reward`` that parses as Python."""
    m = _DEF.search(text)
    if m is None:
        return None
    lines = text.splitlines()
    idx = text.count("\n", 0, m.start())
    end = None
    for e in range(len(lines), idx, -1):
        if _parses("\n".join(lines[idx:e])):
            end = e
            break
    if end is None:
        return "\n".join(lines[idx:])      # does not parse; let validation report the syntax error
    start = idx
    for s in range(idx - 1, max(idx - 400, 0) - 1, -1):   # helpers and constants written before it
        if _parses("\n".join(lines[s:end])):
            start = s
    return "\n".join(lines[start:end])


def _clean(code: str) -> str:
    # `np` is provided by the sandbox; the ubiquitous `import numpy as np` line is dropped (only
    # that exact line: any other import is left for the sandbox to reject).
    code = _NUMPY_IMPORT.sub("", code)
    return code.strip("\n") + "\n"


def extract_code(reply_text: str) -> str:
    """The reward code in an LLM reply.

    Order of preference: the first ```python (or ```py) block that defines compute_reward; any
    other fenced block that defines it; bare ``def compute_reward`` text outside a fence (plus the
    contiguous lines around it that parse); an unterminated fence counts as running to the end of
    the reply.  A top-level ``import numpy as np`` line is removed.  Raises :class:`NoCodeError`
    with the reason when there is no such code.
    """
    if not reply_text or not reply_text.strip():
        raise NoCodeError("the reply is empty")
    blocks = _blocks(reply_text)
    for tag, body, _ in blocks:
        if tag in _PY_TAGS and _DEF.search(body):
            return _clean(body)
    for tag, body, _ in blocks:
        if _DEF.search(body):
            return _clean(body)
    outside = reply_text
    for _, _, (a, b) in reversed(blocks):
        outside = outside[:a] + "\n" + outside[b:]
    bare = _bare_code(outside)
    if bare is not None:
        return _clean(bare)
    if any(tag in _PY_TAGS for tag, _, _ in blocks):
        raise NoCodeError("the reply has a ```python block, but it does not define compute_reward(state) "
                          "at the top level")
    if re.search(r"def\s+compute_reward", reply_text):
        raise NoCodeError("the reply mentions compute_reward but has no top-level definition of it")
    raise NoCodeError("the reply contains no ```python block defining compute_reward(state)")


def strip_code_blocks(reply_text: str) -> str:
    """The reply without its fenced code blocks (the author's explanation), whitespace-normalised."""
    text = reply_text or ""
    for _, _, (a, b) in reversed(_blocks(text)):
        text = text[:a] + text[b:]
    return re.sub(r"\n{3,}", "\n\n", text).strip()


def _intent_section(intent: dict) -> list[str]:
    """How success is measured (the intent): the reward should lead there; it cannot change it."""
    from prism.intent.task import as_intent
    return ["# How success is measured", "",
            "Success is measured by this predicate, not by your reward; write a reward that leads the policy "
            "to meet it:", "", as_intent(intent).describe(), ""]
