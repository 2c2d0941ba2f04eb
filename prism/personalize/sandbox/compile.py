"""Layer 2: defining validated reward code in a restricted namespace and checking what it returns."""
from __future__ import annotations

import ast
import math
import types
from typing import Any, Callable, Mapping

import numpy as np

from prism.personalize.sandbox.errors import RewardError, RewardValidationError
from prism.personalize.sandbox.validate import (
    MATH_ALLOWED,
    MAX_CHARS,
    REWARD_FILENAME,
    SAFE_BUILTINS,
    validate_source,
)

__all__ = ["compile_reward", "RewardFunction", "check_output", "restricted_math", "MAX_COMPONENTS"]

MAX_COMPONENTS = 32         # most reward components one function may return


def restricted_math() -> types.SimpleNamespace:
    """What the name ``math`` refers to in reward code: only the :data:`MATH_ALLOWED` members."""
    return types.SimpleNamespace(**{n: getattr(math, n) for n in sorted(MATH_ALLOWED)})


class _Prepare(ast.NodeTransformer):
    """Drop what carries no meaning once validated: annotations (they would be evaluated at
    definition time) and the accepted imports (the namespace provides what they name)."""

    def visit_Import(self, node: ast.Import) -> ast.AST:
        return ast.copy_location(ast.Pass(), node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> ast.AST:
        return ast.copy_location(ast.Pass(), node)

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        node.returns = None
        self.generic_visit(node)
        return node

    def visit_arg(self, node: ast.arg) -> ast.AST:
        node.annotation = None
        return node

    def visit_AnnAssign(self, node: ast.AnnAssign) -> ast.AST:
        if node.value is None:
            return ast.copy_location(ast.Pass(), node)
        return ast.copy_location(ast.Assign(targets=[node.target], value=node.value), node)


def _reward_lineno(tb) -> int | None:
    line = None
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == REWARD_FILENAME:
            line = tb.tb_lineno
        tb = tb.tb_next
    return line


def _describe_exception(e: BaseException, code: str = "") -> str:
    line = _reward_lineno(e.__traceback__)
    msg = str(e)
    if len(msg) > 300:
        msg = msg[:300] + "..."
    where = f" at line {line}" if line is not None else ""
    hint = ""
    if isinstance(e, TypeError) and "math." in code and "converted to Python scalar" in msg:
        hint = " (math.<function> takes one number; use np.<function> on arrays)"
    return f"compute_reward raised {type(e).__name__}{where}: {msg}{hint}"


def _num_envs(state: Mapping[str, Any]) -> int:
    for key in ("eef_pos", "cube_pos"):
        if key in state:
            return int(np.shape(state[key])[0])
    for v in state.values():
        shp = np.shape(v)
        if shp:
            return int(shp[0])
    raise RewardError("cannot infer num_envs from the state: no array field has a leading axis")


def _as_float_vector(value: Any, n: int, what: str, *, allow_broadcast: bool) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except Exception as e:  # noqa: BLE001 - anything odd the code returned
        raise RewardError(f"{what} could not be converted to an array ({type(e).__name__}: {e})") from None
    if arr.dtype.kind not in "biuf":
        raise RewardError(f"{what} must be a real numeric array, got dtype {arr.dtype}")
    if allow_broadcast:
        if arr.shape not in ((), (1,), (n,)):
            raise RewardError(f"{what} must have shape ({n},) (or be a scalar), got {arr.shape}")
        arr = np.broadcast_to(arr, (n,))
    elif arr.shape != (n,):
        raise RewardError(f"{what} must have shape (num_envs,) = ({n},), got {arr.shape}")
    out = np.array(arr, dtype=np.float64, copy=True)
    if not np.isfinite(out).all():
        bad = int((~np.isfinite(out)).sum())
        raise RewardError(f"{what} has {bad} non-finite value(s) (NaN or inf) out of {n}")
    return out


def check_output(out: Any, n: int, max_components: int = MAX_COMPONENTS
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Validate what compute_reward returned; return (reward float64 (n,), {name: float64 (n,)})."""
    if isinstance(out, tuple) and len(out) == 2:
        reward_raw, comps_raw = out
        if comps_raw is None:
            comps_raw = {}
            reward_only = True
        elif not isinstance(comps_raw, dict):
            raise RewardError(f"components (second return value) must be a dict name -> array, "
                              f"got {type(comps_raw).__name__}")
        else:
            reward_only = False
    elif isinstance(out, (tuple, dict)) or out is None:
        raise RewardError(f"compute_reward must return (reward, components); got "
                          f"{type(out).__name__}" + (f" of length {len(out)}" if isinstance(out, tuple) else ""))
    else:
        reward_raw, comps_raw, reward_only = out, {}, True
    reward = _as_float_vector(reward_raw, n, "reward", allow_broadcast=False)
    if len(comps_raw) > max_components:
        raise RewardError(f"too many reward components ({len(comps_raw)}; the limit is {max_components})")
    comps: dict[str, np.ndarray] = {}
    for k, v in comps_raw.items():
        if not isinstance(k, str) or not k or len(k) > 64 or not k.isprintable():
            raise RewardError(f"component names must be non-empty printable strings of at most 64 "
                              f"characters, got {k!r:.80}")
        comps[k] = _as_float_vector(v, n, f"component {k!r}", allow_broadcast=True)
    if reward_only and not comps:
        comps = {"reward": reward.copy()}
    return reward, comps


class RewardFunction:
    """A compiled, validated reward: ``fn(state) -> (reward (N,) float64, {name: (N,) float64})``.

    Every call passes the code read-only views of the state (a fresh dict each time), silences
    numpy floating-point warnings (non-finite outputs are errors anyway), and checks the outputs.
    Any failure raises :class:`RewardError`.
    """

    def __init__(self, fn: Callable, code: str, *, max_components: int = MAX_COMPONENTS):
        self.raw = fn
        self.code = code
        self.max_components = max_components

    def __reduce__(self):
        # pickled as its source: a data-parallel rank validates and compiles the same code again
        return (_recompile, (self.code, self.max_components))

    def __call__(self, state: Mapping[str, Any], num_envs: int | None = None
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        n = _num_envs(state) if num_envs is None else int(num_envs)
        view: dict[str, np.ndarray] = {}
        for k, v in state.items():
            a = np.asarray(v).view()
            a.flags.writeable = False
            view[k] = a
        return self._evaluate(view, n)

    def _evaluate(self, view: dict[str, np.ndarray], n: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        try:
            with np.errstate(all="ignore"):
                out = self.raw(view)
        except RewardError:
            raise
        except Exception as e:  # noqa: BLE001 - the code is untrusted; report whatever it raised
            raise RewardError(_describe_exception(e, self.code)) from None
        return check_output(out, n, self.max_components)


def _recompile(code: str, max_components: int) -> RewardFunction:
    return compile_reward(code, max_components=max_components)


def compile_reward(code: str, *, max_chars: int = MAX_CHARS,
                   max_components: int = MAX_COMPONENTS) -> RewardFunction:
    """Validate ``code`` and define it in a restricted namespace; return the wrapped compute_reward.

    The namespace holds ``np`` (numpy), ``math`` (:func:`restricted_math`) and the builtins of
    :data:`SAFE_BUILTINS`; the accepted imports and all annotations are removed first.
    Raises :class:`RewardValidationError` (a :class:`RewardError`) when validation fails and
    :class:`RewardError` when defining the module fails.  Defining runs only function definitions
    and literal constants, so it is safe to do in-process.
    """
    errors = validate_source(code, max_chars=max_chars)
    if errors:
        raise RewardValidationError(errors)
    try:
        tree = ast.parse(code, filename=REWARD_FILENAME, mode="exec")
        tree = ast.fix_missing_locations(_Prepare().visit(tree))
        codeobj = compile(tree, REWARD_FILENAME, "exec")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as e:
        raise RewardError(f"reward code failed to compile: {type(e).__name__}: {e}") from None
    namespace: dict[str, Any] = {"__builtins__": dict(SAFE_BUILTINS), "np": np, "math": restricted_math(),
                                 "__name__": "prism_reward"}
    try:
        exec(codeobj, namespace)  # noqa: S102 - validated module: only defs and literals run here
    except Exception as e:  # noqa: BLE001
        raise RewardError("defining the reward module failed: " + _describe_exception(e).replace(
            "compute_reward raised ", "")) from None
    fn = namespace.get("compute_reward")
    if not callable(fn):
        raise RewardError("the code does not define compute_reward")
    return RewardFunction(fn, code, max_components=max_components)
