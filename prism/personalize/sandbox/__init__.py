"""Checking, compiling and isolating untrusted reward code.

Reward code is Python source (written by an LLM, a person, or anything else) that defines
``compute_reward(state) -> (reward, components)`` over the batched state dict of
:mod:`prism.tasks.state_api`.  It may use the names ``np`` (numpy) and ``math`` (a restricted
math), both provided here, define helper functions and module-level constants, and nothing else.

Threat model
------------
The code is *untrusted but not adversarially optimised against a kernel*: it comes from an LLM that
may hallucinate imports, loop forever, allocate absurd arrays, return NaN or wrong shapes, or
(through prompt injection in the instruction or feedback) try the classic Python sandbox escapes
(``().__class__.__bases__[0].__subclasses__()``, ``getattr`` tricks, ``np.load``/``np.save``, str
``format`` attribute walks, ...).  What we protect is the host process (the personalization loop
and the web console), the files on disk, and the numbers that go into training.  Pure-Python
sandboxes are known to be porous, so no single layer is trusted; the layers are:

1. :func:`validate_source` (:mod:`.validate`) -- an AST *allow-list*: only a small set of node
   types; no names or attributes starting with ``_``, no dangerous builtins, no
   ``global``/``nonlocal``, classes, ``while``, ``try``/``raise``, ``with``, async, generators,
   f-strings or decorators; attribute access on ``np`` is limited to numeric functions/constants
   (:data:`NP_ALLOWED`), on ``math`` to scalar functions/constants (:data:`MATH_ALLOWED`) and on
   anything else to a short list of array/dict methods (:data:`GENERIC_ATTRS`); ``np`` and
   ``math`` cannot be aliased or rebound; module-level code is limited to function definitions
   and literal constants (so *defining* the code runs nothing expensive); ``range`` with a
   constant bound above :data:`MAX_RANGE` is rejected; direct recursion is rejected;
   ``state["name"]`` with a name that is not in the state API is rejected.  The only imports
   accepted are those that name what the namespace already provides (:data:`ALLOWED_IMPORTS`:
   ``import numpy as np``, ``import math``, ``from typing import ...`` whose names may appear in
   annotations only, ``from __future__ import annotations``); every other import is rejected.
   ``try``/``except`` and ``raise`` are rejected on purpose: nothing in a reward needs them and an
   ``except`` could swallow the errors the wrapper relies on.  ``assert`` and ``lambda`` are allowed.
2. :func:`compile_reward` (:mod:`.compile`) -- removes the accepted imports and all annotations,
   executes the module in a fresh namespace whose ``__builtins__`` holds only
   :data:`SAFE_BUILTINS`, and wraps ``compute_reward`` in :class:`RewardFunction`, which hands
   the code read-only views of the state and validates every output (shape ``(num_envs,)``,
   finite, numeric; components a ``str -> array`` dict).  Any failure raises :class:`RewardError`
   with a reason that can be fed back to the author.
3. :func:`trial_run` (:mod:`.worker`) -- runs the compiled candidate on sample states (short
   rollouts of the real environment, :mod:`.samples`) inside a separate, killable process with an
   address-space limit and no permission to write files, under a wall-clock timeout per call.  It
   catches infinite loops, huge allocations, exceptions, NaN and shape errors before any training
   starts, and never raises for a faulty candidate.
4. :class:`SandboxedReward` (:mod:`.worker`) -- the same isolation for *every* call: a persistent
   worker process that receives the state through a shared-memory file and returns reward +
   components through it, with a per-call timeout.  ``prism bench sandbox`` measures its per-call
   overhead on top of the reward's own run time (docs/results.md records it).
5. The loop trains each candidate in its own worker process anyway; :func:`apply_limits`
   (:mod:`.limits`) sets resource limits for such workers.  After a successful trial run that
   worker may call the :class:`RewardFunction` in-process (the fast path), since layers 1-2 still
   apply on every call.

Not covered: CPU-time side channels, denial of service through data-dependent run time *after* the
trial run (the worker's own limits and the per-call timeout of :class:`SandboxedReward` cover
that), and bugs in numpy itself.

Return convention: ``compute_reward`` returns ``(reward, components)``; a 2-tuple is always read
that way (``components`` may also be ``None``).  Returning the reward alone (an array, not a
tuple) is accepted; its components are then ``{"reward": reward}``.  Components are *not* required
to sum to the reward.
"""
from __future__ import annotations

from prism.personalize.sandbox.compile import MAX_COMPONENTS, RewardFunction, check_output, compile_reward
from prism.personalize.sandbox.errors import RewardCrash, RewardError, RewardTimeout, RewardValidationError
from prism.personalize.sandbox.limits import DEFAULT_MEMORY_MB, apply_limits
from prism.personalize.sandbox.samples import field_shape, make_sample_state, sample_states, trial_states
from prism.personalize.sandbox.validate import (
    ALLOWED_IMPORTS,
    FORBIDDEN_NAMES,
    GENERIC_ATTRS,
    MATH_ALLOWED,
    MAX_CHARS,
    MAX_RANGE,
    NP_ALLOWED,
    REWARD_FILENAME,
    SAFE_BUILTINS,
    validate_source,
)
from prism.personalize.sandbox.worker import SandboxedReward, TrialResult, trial_run

__all__ = [
    "RewardError", "RewardValidationError", "RewardTimeout", "RewardCrash", "check_output",
    "validate_source", "compile_reward", "RewardFunction",
    "SandboxedReward", "trial_run", "TrialResult",
    "apply_limits", "make_sample_state", "sample_states", "trial_states", "field_shape",
    "MAX_CHARS", "MAX_RANGE", "MAX_COMPONENTS", "DEFAULT_MEMORY_MB", "NP_ALLOWED", "MATH_ALLOWED",
    "GENERIC_ATTRS", "SAFE_BUILTINS", "FORBIDDEN_NAMES", "ALLOWED_IMPORTS", "REWARD_FILENAME",
]
