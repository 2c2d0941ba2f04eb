"""Checking, compiling and isolating untrusted reward code.

Reward code is Python source (written by an LLM, a person, or anything else) that defines
``compute_reward(state) -> (reward, components)`` over the batched state dict of
:mod:`prism.tasks.state_api`.  It may use the name ``np`` (numpy, provided here), define helper
functions and module-level constants, and nothing else.

Threat model
------------
The code is *untrusted but not adversarially optimised against a kernel*: it comes from an LLM that
may hallucinate imports, loop forever, allocate absurd arrays, return NaN or wrong shapes, or
(through prompt injection in the instruction or feedback) try the classic Python sandbox escapes
(``().__class__.__bases__[0].__subclasses__()``, ``getattr`` tricks, ``np.load``/``np.save``, str
``format`` attribute walks, ...).  What we protect is the host process (the personalization loop
and the web console), the files on disk, and the numbers that go into training.  Pure-Python
sandboxes are known to be porous, so no single layer is trusted; the layers are:

1. :func:`validate_source` -- an AST *allow-list*: only a small set of node types; no imports, no
   names or attributes starting with ``_``, no dangerous builtins, no ``global``/``nonlocal``,
   classes, ``while``, ``try``/``raise``, ``with``, async, generators, f-strings or decorators;
   attribute access on ``np`` is limited to numeric functions/constants (:data:`NP_ALLOWED`) and
   attribute access on anything else to a short list of array/dict methods
   (:data:`GENERIC_ATTRS`); ``np`` cannot be aliased or rebound; module-level code is limited to
   function definitions and literal constants (so *defining* the code runs nothing expensive);
   ``range`` with a constant bound above :data:`MAX_RANGE` is rejected; direct recursion is
   rejected; ``state["name"]`` with a name that is not in the state API is rejected.
   ``try``/``except`` and ``raise`` are rejected on purpose: nothing in a reward needs them and an
   ``except`` could swallow the errors the wrapper relies on.  ``assert`` and ``lambda`` are allowed.
2. :func:`compile_reward` -- executes the module in a fresh namespace whose ``__builtins__`` holds
   only :data:`SAFE_BUILTINS`, and wraps ``compute_reward`` in :class:`RewardFunction`, which hands
   the code read-only views of the state and validates every output (shape ``(num_envs,)``,
   finite, numeric; components a ``str -> array`` dict).  Any failure raises :class:`RewardError`
   with a reason that can be fed back to the author.
3. :func:`trial_run` -- runs the compiled candidate once (on sample states) inside a separate,
   killable process with an address-space limit and no permission to write files, under a
   wall-clock timeout.  It catches infinite loops, huge allocations, exceptions, NaN and shape
   errors before any training starts, and never raises for a faulty candidate.
4. :class:`SandboxedReward` -- the same isolation for *every* call: a persistent worker process
   that receives the state through a shared-memory file and returns reward + components through
   it, with a per-call timeout.  Measured overhead for 256 envs x 27 fields: about 0.1-0.2 ms
   per call on two shared CPU cores, on top of the reward's own run time (re-measure with
   ``python -m prism.personalize.sandbox``).
5. The loop trains each candidate in its own worker process anyway; :func:`apply_limits` sets
   resource limits for such workers.  After a successful trial run that worker may call the
   :class:`RewardFunction` in-process (the fast path), since layers 1-2 still apply on every call.

Not covered: CPU-time side channels, denial of service through data-dependent run time *after* the
trial run (the worker's own limits and the per-call timeout of :class:`SandboxedReward` cover
that), and bugs in numpy itself.

Return convention: ``compute_reward`` returns ``(reward, components)``; a 2-tuple is always read
that way (``components`` may also be ``None``).  Returning the reward alone (an array, not a
tuple) is accepted; its components are then ``{"reward": reward}``.  Components are *not* required
to sum to the reward.
"""
from __future__ import annotations

import argparse
import ast
import difflib
import math
import mmap
import multiprocessing
import os
import pickle
import sys
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from prism.tasks.state_api import CUBE_HALF, STATE_FIELDS, STATE_NAMES, TABLE_Z

__all__ = [
    "RewardError", "RewardValidationError", "RewardTimeout", "RewardCrash", "check_output",
    "validate_source", "compile_reward", "RewardFunction",
    "SandboxedReward", "trial_run", "TrialResult",
    "apply_limits", "make_sample_state", "field_shape",
    "MAX_CHARS", "MAX_RANGE", "MAX_COMPONENTS", "DEFAULT_MEMORY_MB", "NP_ALLOWED", "GENERIC_ATTRS", "SAFE_BUILTINS",
]

MAX_CHARS = 20_000          # default bound on the source size
MAX_RANGE = 100_000         # constant range(...) bounds above this are rejected statically
MAX_COMPONENTS = 32         # most reward components one function may return
REWARD_FILENAME = "<reward>"
DEFAULT_MEMORY_MB = 512     # address space a sandbox worker may allocate beyond its start-up size


from prism.errors import RewardError  # noqa: E402


class RewardValidationError(RewardError):
    """The source was rejected by :func:`validate_source`; ``errors`` lists every reason."""

    def __init__(self, errors: list[str]):
        self.errors = list(errors)
        super().__init__("reward code rejected: " + "; ".join(self.errors))


class RewardTimeout(RewardError):
    """A call to the reward code ran past its wall-clock limit (the worker was killed)."""


class RewardCrash(RewardError):
    """The sandbox worker process died (e.g. killed by a signal) or did not start."""


# ----------------------------------------------------------------------------------------------
# allow-lists
# ----------------------------------------------------------------------------------------------

_SAFE_BUILTIN_NAMES = (
    "abs", "min", "max", "range", "len", "float", "int", "bool", "dict", "list", "tuple", "set",
    "zip", "enumerate", "sum", "round", "isinstance", "all", "any", "sorted", "reversed", "divmod",
    "pow", "str", "slice",
)
SAFE_BUILTINS: dict[str, Any] = {n: getattr(__import__("builtins"), n) for n in _SAFE_BUILTIN_NAMES}
SAFE_BUILTINS.update({"True": True, "False": False, "None": None})

# Names that are refused with a specific message (they are not in SAFE_BUILTINS either).
FORBIDDEN_NAMES = frozenset({
    "exec", "eval", "compile", "open", "getattr", "setattr", "delattr", "hasattr", "globals",
    "locals", "vars", "dir", "input", "breakpoint", "help", "memoryview", "type", "object", "super",
    "classmethod", "staticmethod", "property", "id", "hash", "print", "exit", "quit", "copyright",
    "credits", "license", "bytes", "bytearray", "format", "repr", "ascii", "chr", "ord", "iter",
    "next", "callable", "issubclass", "map", "filter", "frozenset", "complex", "bin", "hex", "oct",
    "aiter", "anext", "os", "sys", "subprocess", "builtins", "importlib", "numpy", "math",
})

# np.<name> that reward code may use (dotted names below a submodule, e.g. "linalg.norm").
NP_ALLOWED = frozenset({
    # constants and dtypes
    "pi", "e", "inf", "nan", "newaxis", "euler_gamma",
    "float16", "float32", "float64", "int8", "int16", "int32", "int64", "uint8", "bool_", "ndarray",
    # construction (sizes are bounded by the memory limit, not statically)
    "array", "asarray", "zeros", "ones", "full", "zeros_like", "ones_like", "full_like", "arange",
    "linspace", "eye", "identity", "stack", "vstack", "hstack", "column_stack", "concatenate",
    "broadcast_to", "expand_dims", "squeeze", "reshape", "atleast_1d", "atleast_2d", "tile",
    "repeat", "transpose", "moveaxis", "swapaxes", "roll", "take", "take_along_axis", "copy",
    # elementwise math
    "abs", "absolute", "fabs", "sign", "sqrt", "square", "cbrt", "exp", "exp2", "expm1", "log",
    "log2", "log10", "log1p", "logaddexp", "power", "float_power", "reciprocal", "negative",
    "add", "subtract", "multiply", "divide", "true_divide", "floor_divide", "mod", "remainder",
    "fmod", "clip", "minimum", "maximum", "fmin", "fmax", "floor", "ceil", "round", "around",
    "rint", "trunc", "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh",
    "tanh", "arcsinh", "arccosh", "arctanh", "hypot", "deg2rad", "rad2deg", "degrees", "radians",
    "sinc", "heaviside", "copysign", "nan_to_num", "interp",
    # logic and comparison
    "where", "select", "isfinite", "isnan", "isinf", "isclose", "allclose", "equal", "not_equal",
    "less", "less_equal", "greater", "greater_equal", "logical_and", "logical_or", "logical_not",
    "logical_xor", "all", "any", "count_nonzero", "nonzero", "argwhere",
    # reductions and linear algebra
    "sum", "prod", "mean", "average", "std", "var", "median", "min", "max", "amin", "amax",
    "nanmin", "nanmax", "nansum", "nanmean", "argmin", "argmax", "argsort", "sort", "cumsum",
    "cumprod", "diff", "percentile", "quantile", "dot", "vdot", "inner", "outer", "matmul",
    "cross", "einsum", "tensordot", "trace",
    "linalg", "linalg.norm", "linalg.det", "linalg.inv", "linalg.solve", "linalg.pinv",
})
_NP_SUBMODULES = frozenset({"linalg"})
_NP_CONSTANTS = frozenset({"pi", "e", "inf", "nan", "euler_gamma"})
_NP_DTYPES = frozenset({"float16", "float32", "float64", "int8", "int16", "int32", "int64", "uint8",
                        "bool_"})
# np functions allowed in module-level constants: their output is no larger than their literal input
_NP_TOPLEVEL_CALLS = frozenset({
    "array", "asarray", "sqrt", "deg2rad", "rad2deg", "radians", "degrees", "cos", "sin", "tan",
    "arccos", "arcsin", "arctan", "arctan2", "exp", "log", "abs", "float32", "float64",
})

# attributes allowed on any other object (arrays, dicts, lists)
GENERIC_ATTRS = frozenset({
    "shape", "ndim", "size", "T", "real", "imag",
    "astype", "reshape", "sum", "mean", "max", "min", "std", "var", "prod", "any", "all", "clip",
    "copy", "dot", "item", "flatten", "ravel", "squeeze", "argmax", "argmin", "argsort", "cumsum",
    "cumprod", "round", "transpose", "conj", "nonzero", "sort", "tolist",
    "get", "items", "keys", "values", "append", "extend", "update", "pop", "setdefault", "count",
    "index",
})

_ALLOWED_NODES: tuple[type, ...] = (
    ast.Module, ast.Expr, ast.FunctionDef, ast.arguments, ast.arg, ast.Return, ast.Assign,
    ast.AugAssign, ast.AnnAssign, ast.Delete, ast.For, ast.If, ast.Pass, ast.Break, ast.Continue,
    ast.Assert, ast.BoolOp, ast.BinOp, ast.UnaryOp, ast.Compare, ast.IfExp, ast.Call, ast.keyword,
    ast.Name, ast.Attribute, ast.Subscript, ast.Slice, ast.Starred, ast.Tuple, ast.List, ast.Dict,
    ast.Set, ast.Constant, ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp,
    ast.comprehension, ast.Lambda, ast.NamedExpr,
    ast.expr_context, ast.boolop, ast.operator, ast.unaryop, ast.cmpop,
)

_FORBIDDEN_NODE_NAMES: dict[type, str] = {
    ast.Import: "import statement", ast.ImportFrom: "import statement",
    ast.ClassDef: "class definition", ast.While: "while loop",
    ast.With: "with statement", ast.AsyncWith: "async with statement",
    ast.Try: "try/except", ast.Raise: "raise statement",
    ast.Global: "global statement", ast.Nonlocal: "nonlocal statement",
    ast.AsyncFunctionDef: "async function", ast.AsyncFor: "async for loop", ast.Await: "await",
    ast.Yield: "yield (generator)", ast.YieldFrom: "yield from (generator)",
    ast.JoinedStr: "f-string", ast.FormattedValue: "f-string",
}
for _name, _label in (("TryStar", "try/except*"), ("Match", "match statement")):
    if hasattr(ast, _name):
        _FORBIDDEN_NODE_NAMES[getattr(ast, _name)] = _label
# parts of forbidden statements: the statement itself is reported, these are not reported again
_SILENT_NODES: tuple[type, ...] = tuple(getattr(ast, n) for n in (
    "alias", "excepthandler", "withitem", "match_case", "pattern") if hasattr(ast, n))


# ----------------------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------------------

def _np_chain(node: ast.Attribute) -> str | None:
    """'linalg.norm' for ``np.linalg.norm``; None when the chain is not rooted at the name np."""
    parts = []
    cur: ast.AST = node
    while isinstance(cur, ast.Attribute):
        parts.append(cur.attr)
        cur = cur.value
    if isinstance(cur, ast.Name) and cur.id == "np":
        return ".".join(reversed(parts))
    return None


class _Huge(Exception):
    pass


def _const_int(node: ast.AST) -> int | None:
    """Value of a small constant integer expression, None when not constant; _Huge when too big."""
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int):
            return None
        v = node.value
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _const_int(node.operand)
        if inner is None:
            return None
        v = -inner if isinstance(node.op, ast.USub) else inner
    elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Pow,
                                                                ast.FloorDiv)):
        a, b = _const_int(node.left), _const_int(node.right)
        if a is None or b is None:
            return None
        if isinstance(node.op, ast.Add):
            v = a + b
        elif isinstance(node.op, ast.Sub):
            v = a - b
        elif isinstance(node.op, ast.Mult):
            v = a * b
        elif isinstance(node.op, ast.FloorDiv):
            if b == 0:
                return None
            v = a // b
        else:
            if b < 0:
                return None
            if b > 64 or abs(a) > 10**6:
                raise _Huge()
            v = a ** b
    else:
        return None
    if abs(v) > 10**30:
        raise _Huge()
    return v


def _is_numeric_const(node: ast.AST) -> bool:
    """A numeric literal expression that is cheap to evaluate (module-level constants)."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, (int, float)) and not isinstance(node.value, complex)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        return _is_numeric_const(node.operand)
    if isinstance(node, ast.Attribute):
        return _np_chain(node) in _NP_CONSTANTS
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, ast.Pow):
            base, exp = node.left, node.right
            base_ok = (isinstance(base, ast.Constant) and isinstance(base.value, (int, float))) or (
                isinstance(base, ast.Attribute) and _np_chain(base) in _NP_CONSTANTS)
            exp_node = exp.operand if (isinstance(exp, ast.UnaryOp)
                                       and isinstance(exp.op, (ast.USub, ast.UAdd))) else exp
            exp_ok = (isinstance(exp_node, ast.Constant) and isinstance(exp_node.value, (int, float))
                      and not isinstance(exp_node.value, bool) and abs(exp_node.value) <= 16)
            return base_ok and exp_ok
        if isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod)):
            return _is_numeric_const(node.left) and _is_numeric_const(node.right)
    return False


def _is_const_expr(node: ast.AST) -> bool:
    """What module-level assignments and function defaults may contain: literals only."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, (int, float, str, bool, type(None))) and not isinstance(
            node.value, complex)
    if _is_numeric_const(node):
        return True
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        return _is_const_expr(node.operand)
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return all(_is_const_expr(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        return all(k is not None and _is_const_expr(k) for k in node.keys) and all(
            _is_const_expr(v) for v in node.values)
    if isinstance(node, ast.Attribute):
        chain = _np_chain(node)
        return chain in _NP_CONSTANTS or chain in _NP_DTYPES
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        if _np_chain(node.func) not in _NP_TOPLEVEL_CALLS:
            return False
        if not all(_is_const_expr(a) for a in node.args):
            return False
        return all(k.arg == "dtype" and isinstance(k.value, ast.Attribute)
                   and _np_chain(k.value) in _NP_DTYPES for k in node.keywords)
    return False


def validate_source(code: str, max_chars: int = MAX_CHARS) -> list[str]:
    """Check reward source against the allow-list; return the reasons it is rejected ([] = accepted).

    Each message starts with ``line N:`` and names the construct.
    """
    if not isinstance(code, str):
        return [f"line 0: reward code must be a str, got {type(code).__name__}"]
    if len(code) > max_chars:
        return [f"line 0: reward code is {len(code)} characters long; the limit is {max_chars}"]
    if "\x00" in code:
        return ["line 0: reward code contains a NUL byte"]
    try:
        tree = ast.parse(code, filename=REWARD_FILENAME, mode="exec")
    except SyntaxError as e:
        return [f"line {e.lineno or 0}: syntax error: {e.msg}"]
    except (MemoryError, RecursionError, ValueError) as e:
        return [f"line 0: could not parse the reward code ({type(e).__name__}: nested too deeply?)"]
    try:
        return _Validator(tree).run()
    except RecursionError:
        return ["line 0: expression nested too deeply"]


class _Validator:
    def __init__(self, tree: ast.Module):
        self.tree = tree
        self.errors: list[str] = []
        self._lines: list[int] = []
        self.parent: dict[int, ast.AST] = {}
        self.nodes: list[ast.AST] = []

    def err(self, node: ast.AST, msg: str) -> None:
        line = self.lineno(node)
        text = f"line {line}: {msg}"
        if text not in self.errors:
            self.errors.append(text)
            self._lines.append(line)

    def lineno(self, node: ast.AST) -> int:
        cur: ast.AST | None = node
        while cur is not None:
            ln = getattr(cur, "lineno", None)
            if ln is not None:
                return ln
            cur = self.parent.get(id(cur))
        return 0

    def run(self) -> list[str]:
        for node in ast.walk(self.tree):
            self.nodes.append(node)
            for child in ast.iter_child_nodes(node):
                self.parent[id(child)] = node
        self.check_module()
        self.check_nodes()
        order = sorted(range(len(self.errors)), key=lambda i: self._lines[i])
        return [self.errors[i] for i in order][:50]

    # -- structure -------------------------------------------------------------------------
    def check_module(self) -> None:
        defs = []
        for stmt in self.tree.body:
            if isinstance(stmt, ast.FunctionDef):
                if stmt.name == "compute_reward":
                    defs.append(stmt)
            elif isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant) and isinstance(
                    stmt.value.value, str):
                pass                                   # docstring
            elif isinstance(stmt, ast.Assign):
                if not all(isinstance(t, ast.Name) or (isinstance(t, ast.Tuple) and all(
                        isinstance(e, ast.Name) for e in t.elts)) for t in stmt.targets):
                    self.err(stmt, "module-level assignments must assign to plain names")
                if not _is_const_expr(stmt.value):
                    self.err(stmt, "module-level values must be literal constants (numbers, strings, "
                                   "tuples/lists/dicts of them, np.pi, np.array([...])); compute "
                                   "everything else inside compute_reward")
            elif isinstance(stmt, ast.AnnAssign):
                if stmt.value is not None and not _is_const_expr(stmt.value):
                    self.err(stmt, "module-level values must be literal constants")
                if not isinstance(stmt.target, ast.Name):
                    self.err(stmt, "module-level assignments must assign to plain names")
            elif isinstance(stmt, ast.Pass):
                pass
            elif type(stmt) in _FORBIDDEN_NODE_NAMES:
                pass                                   # reported by check_nodes
            else:
                self.err(stmt, f"{type(stmt).__name__} statement at module level is not allowed; "
                               "only function definitions and constant assignments are")
        if not defs:
            self.err(self.tree, "the code must define a top-level function compute_reward(state)")
        elif len(defs) > 1:
            self.err(defs[1], "compute_reward is defined more than once")
        else:
            fn = defs[0]
            a = fn.args
            n_pos = len(a.posonlyargs) + len(a.args)
            if n_pos != 1 or a.vararg or a.kwarg or a.kwonlyargs:
                self.err(fn, "compute_reward must take exactly one parameter (state)")
        # defaults of every function are evaluated when the module is defined: literals only
        for node in self.nodes:
            if isinstance(node, ast.FunctionDef) and self.parent.get(id(node)) is self.tree:
                for d in list(node.args.defaults) + [d for d in node.args.kw_defaults if d]:
                    if not _is_const_expr(d):
                        self.err(d, f"default values of {node.name}() must be literal constants")

    # -- every node ------------------------------------------------------------------------
    def check_nodes(self) -> None:
        bound: set[str] = {"_"}
        state_params: set[str] = {"state"}
        for node in self.nodes:
            if isinstance(node, ast.Name) and isinstance(node.ctx, (ast.Store, ast.Del)):
                bound.add(node.id)
            elif isinstance(node, ast.FunctionDef):
                bound.add(node.name)
                if node.name == "compute_reward" and self.parent.get(id(node)) is self.tree:
                    for a in node.args.posonlyargs + node.args.args:
                        state_params.add(a.arg)
            elif isinstance(node, ast.arg):
                bound.add(node.arg)

        for node in self.nodes:
            t = type(node)
            if t in _FORBIDDEN_NODE_NAMES:
                self.err(node, f"{_FORBIDDEN_NODE_NAMES[t]} is not allowed")
                continue
            if isinstance(node, _SILENT_NODES):
                continue
            if not isinstance(node, _ALLOWED_NODES):
                self.err(node, f"{t.__name__} is not allowed")
                continue
            if isinstance(node, ast.Name):
                self.check_name(node, bound)
            elif isinstance(node, ast.Attribute):
                self.check_attribute(node)
            elif isinstance(node, ast.FunctionDef):
                for d in node.decorator_list:
                    self.err(d, "decorators are not allowed")
                self.check_identifier(node, node.name, "function name")
                if node.name == "np" or node.name in FORBIDDEN_NAMES:
                    self.err(node, f"a function may not be called {node.name!r}")
                self.check_recursion(node)
            elif isinstance(node, ast.arg):
                self.check_identifier(node, node.arg, "parameter name")
                if node.arg == "np" or node.arg in FORBIDDEN_NAMES:
                    self.err(node, f"a parameter may not be called {node.arg!r}")
            elif isinstance(node, ast.keyword):
                if node.arg is not None:
                    self.check_identifier(node, node.arg, "keyword argument")
            elif isinstance(node, ast.Constant):
                if isinstance(node.value, bytes):
                    self.err(node, "bytes literals are not allowed")
                elif isinstance(node.value, complex):
                    self.err(node, "complex literals are not allowed")
            elif isinstance(node, ast.comprehension):
                if node.is_async:
                    self.err(node, "async comprehensions are not allowed")
            elif isinstance(node, ast.Call):
                self.check_call(node, state_params)
            elif isinstance(node, ast.Subscript):
                self.check_state_key(node, node.value, node.slice, state_params)

    def check_identifier(self, node: ast.AST, ident: str, what: str) -> None:
        if ident.startswith("_") and ident != "_":
            self.err(node, f"{what} {ident!r} starts with an underscore, which is not allowed")

    def check_name(self, node: ast.Name, bound: set[str]) -> None:
        name = node.id
        if name.startswith("_") and name != "_":
            self.err(node, f"name {name!r} starts with an underscore, which is not allowed")
            return
        if name in FORBIDDEN_NAMES:
            self.err(node, f"{name!r} is not allowed")
            return
        if name == "np":
            parent = self.parent.get(id(node))
            if not isinstance(node.ctx, ast.Load):
                self.err(node, "the name 'np' may not be assigned")
            elif not (isinstance(parent, ast.Attribute) and parent.value is node):
                self.err(node, "'np' may only be used as np.<function> (e.g. np.clip); it cannot be "
                               "passed around or aliased")
            return
        if isinstance(node.ctx, ast.Load) and name not in bound and name not in SAFE_BUILTINS:
            self.err(node, f"unknown name {name!r} (available: np, your own variables and functions, "
                           f"and the builtins {', '.join(_SAFE_BUILTIN_NAMES)})")

    def check_attribute(self, node: ast.Attribute) -> None:
        if node.attr.startswith("_"):
            self.err(node, f"attribute {node.attr!r} starts with an underscore, which is not allowed")
            return
        if not isinstance(node.ctx, ast.Load):
            self.err(node, f"assigning or deleting attributes ('.{node.attr}') is not allowed")
            return
        parent = self.parent.get(id(node))
        chain = _np_chain(node)
        if chain is not None:
            inner = isinstance(parent, ast.Attribute) and parent.value is node
            if inner and chain in _NP_SUBMODULES:
                return                                  # checked as part of np.linalg.<name>
            if chain in _NP_SUBMODULES or chain not in NP_ALLOWED:
                self.err(node, f"np.{chain} is not allowed (only numeric numpy functions and "
                               f"constants such as np.clip, np.exp, np.linalg.norm, np.where, np.pi)")
            return
        if node.attr not in GENERIC_ATTRS:
            self.err(node, f"attribute '.{node.attr}' is not allowed (arrays/dicts allow only a few "
                           f"attributes such as .shape, .sum(), .astype(), .reshape(), .get(); use "
                           f"np.<function> for numpy functions)")

    def check_recursion(self, fn: ast.FunctionDef) -> None:
        for node in ast.walk(fn):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == fn.name:
                self.err(node, f"recursion ({fn.name} calls itself) is not allowed")

    def check_call(self, node: ast.Call, state_params: set[str]) -> None:
        f = node.func
        if isinstance(f, ast.Name) and f.id == "range":
            try:
                vals = [_const_int(a) for a in node.args]
            except _Huge:
                self.err(node, f"range(...) with more than {MAX_RANGE} iterations is not allowed")
                return
            if vals and all(v is not None for v in vals) and len(vals) <= 3:
                try:
                    n = len(range(*vals))  # type: ignore[arg-type]
                except (ValueError, OverflowError):
                    n = MAX_RANGE + 1
                if n > MAX_RANGE:
                    self.err(node, f"range(...) with {n} iterations is not allowed "
                                   f"(limit {MAX_RANGE}); vectorize over the env axis instead")
        if (isinstance(f, ast.Attribute) and f.attr == "get" and node.args):
            self.check_state_key(node, f.value, node.args[0], state_params)

    def check_state_key(self, node: ast.AST, value: ast.AST, key: ast.AST, state_params: set[str]) -> None:
        if not (isinstance(value, ast.Name) and value.id in state_params):
            return
        if isinstance(key, ast.Constant) and isinstance(key.value, str) and key.value not in STATE_NAMES:
            close = difflib.get_close_matches(key.value, sorted(STATE_NAMES), n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            self.err(node, f"unknown state field {key.value!r}{hint}; see the state API")


# ----------------------------------------------------------------------------------------------
# compilation and output validation
# ----------------------------------------------------------------------------------------------

class _StripAnnotations(ast.NodeTransformer):
    """Annotations would be evaluated at definition time; they carry no meaning here, so drop them."""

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


def _describe_exception(e: BaseException) -> str:
    line = _reward_lineno(e.__traceback__)
    msg = str(e)
    if len(msg) > 300:
        msg = msg[:300] + "..."
    where = f" at line {line}" if line is not None else ""
    return f"compute_reward raised {type(e).__name__}{where}: {msg}"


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
            raise RewardError(_describe_exception(e)) from None
        return check_output(out, n, self.max_components)


def compile_reward(code: str, *, max_chars: int = MAX_CHARS,
                   max_components: int = MAX_COMPONENTS) -> RewardFunction:
    """Validate ``code`` and define it in a restricted namespace; return the wrapped compute_reward.

    Raises :class:`RewardValidationError` (a :class:`RewardError`) when validation fails and
    :class:`RewardError` when defining the module fails.  Defining runs only function definitions
    and literal constants, so it is safe to do in-process.
    """
    errors = validate_source(code, max_chars=max_chars)
    if errors:
        raise RewardValidationError(errors)
    try:
        tree = ast.parse(code, filename=REWARD_FILENAME, mode="exec")
        tree = ast.fix_missing_locations(_StripAnnotations().visit(tree))
        codeobj = compile(tree, REWARD_FILENAME, "exec")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as e:
        raise RewardError(f"reward code failed to compile: {type(e).__name__}: {e}") from None
    namespace: dict[str, Any] = {"__builtins__": dict(SAFE_BUILTINS), "np": np,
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


# ----------------------------------------------------------------------------------------------
# resource limits
# ----------------------------------------------------------------------------------------------

def _vm_size_bytes() -> int:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def apply_limits(memory_mb: float | None = None, *, headroom: bool = False, cpu_s: float | None = None,
                 no_files: bool = False, no_core: bool = True) -> dict[str, int]:
    """Set resource limits on the *current* process (call it first thing in a worker).

    memory_mb: address-space limit (RLIMIT_AS) in MiB; with ``headroom=True`` it is added to the
      process's current address-space size (robust against however much numpy/BLAS reserved at
      import).  Note: CUDA reserves huge virtual ranges, so do not put an RLIMIT_AS on a process
      that will use a GPU; limit its children or rely on cgroups instead.
    cpu_s: CPU-seconds limit (RLIMIT_CPU; SIGXCPU then kills the process).
    no_files: RLIMIT_FSIZE = 0, i.e. the process cannot grow any file (pipes and already-sized
      shared-memory mappings still work).  Only for processes that never need to write files.
    no_core: no core dumps.
    Soft and hard limits are both set, so the process cannot raise them again.  Returns the limits
    applied (name -> value).  Silently skips limits the platform does not support.
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - non-POSIX
        return {}
    applied: dict[str, int] = {}

    def _set(name: str, value: int) -> None:
        lim = getattr(resource, name, None)
        if lim is None:
            return
        soft, hard = resource.getrlimit(lim)
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(lim, (value, value))
        applied[name] = value

    if memory_mb is not None:
        limit = int(memory_mb * 1024 * 1024)
        if headroom:
            limit += _vm_size_bytes()
        _set("RLIMIT_AS", limit)
    if cpu_s is not None:
        _set("RLIMIT_CPU", max(1, int(math.ceil(cpu_s))))
    if no_files:
        _set("RLIMIT_FSIZE", 0)
    if no_core:
        _set("RLIMIT_CORE", 0)
    return applied


# ----------------------------------------------------------------------------------------------
# isolated execution
# ----------------------------------------------------------------------------------------------

def _align(x: int, a: int = 64) -> int:
    return (x + a - 1) // a * a


def _worker_main(conn, code: str, memory_mb: float | None, max_components: int) -> None:
    """Body of the sandbox worker process."""
    try:
        apply_limits(memory_mb, headroom=True, no_files=True)
        fn = compile_reward(code, max_components=max_components)
    except BaseException as e:  # noqa: BLE001
        try:
            conn.send(("error", str(e) if isinstance(e, RewardError) else f"{type(e).__name__}: {e}"))
        finally:
            return
    conn.send(("ready", None))
    mm = None
    template: dict[str, np.ndarray] = {}
    out = None
    n = 0
    last_names: tuple[str, ...] | None = None
    while True:
        try:
            msg = conn.recv_bytes()
        except (EOFError, OSError):
            return
        if msg == b"c":                       # hot path: raw bytes, no pickling
            try:
                reward, comps = fn._evaluate(dict(template), n)
                out[0] = reward
                for i, v in enumerate(comps.values()):
                    out[1 + i] = v
                names = tuple(comps)
                if names == last_names:
                    conn.send_bytes(b"o")
                else:
                    conn.send_bytes(b"n" + "\x00".join(names).encode())
                    last_names = names
            except RewardError as e:
                conn.send_bytes(b"e" + str(e).encode("utf-8", "replace"))
            except BaseException as e:  # noqa: BLE001
                conn.send_bytes(b"e" + f"{type(e).__name__}: {e}".encode("utf-8", "replace"))
            continue
        msg = pickle.loads(msg)
        op = msg[0]
        if op == "layout":
            _, path, specs, n, out_offset, size = msg
            template = {}
            out = None
            if mm is not None:
                try:
                    mm.close()
                except BufferError:
                    pass
            fd = os.open(path, os.O_RDWR)
            try:
                mm = mmap.mmap(fd, size)
            finally:
                os.close(fd)
            for name, shape, dtype, off in specs:
                a = np.ndarray(shape, dtype=np.dtype(dtype), buffer=mm, offset=off)
                a.flags.writeable = False
                template[name] = a
            out = np.ndarray((1 + max_components, n), dtype=np.float64, buffer=mm, offset=out_offset)
            last_names = None
            conn.send_bytes(b"l")
        elif op == "close":
            return


class SandboxedReward:
    """Run reward code in a separate worker process, one call per environment step.

    ``SandboxedReward(code)(state) -> (reward (N,) float64, {name: (N,) float64})``, like
    :class:`RewardFunction`, but the code runs in a child process with an address-space limit of
    ``memory_mb`` MiB beyond its start-up size, no permission to write files, and a wall-clock
    ``timeout_s`` per call.  The state travels through a shared-memory file (re-created only when
    the set of fields, shapes or dtypes changes) and a pipe carries only a tiny message each way.

    A timeout raises :class:`RewardTimeout`, a dead worker :class:`RewardCrash` (both
    :class:`RewardError`); the worker is killed and (with ``restart=True``) started again on the
    next call.  Faults of the code itself
    (exceptions, NaN, bad shapes) raise :class:`RewardError` and leave the worker running.

    The worker is a daemonic ``multiprocessing`` child (``start_method`` default ``"spawn"``, safe
    with threads in the parent); a daemonic process cannot create it, so call this from the main
    process or a non-daemonic worker.
    """

    def __init__(self, code: str, *, timeout_s: float = 2.0, memory_mb: float | None = DEFAULT_MEMORY_MB,
                 max_components: int = MAX_COMPONENTS, start_method: str = "spawn",
                 startup_timeout_s: float = 60.0, restart: bool = True):
        errors = validate_source(code)
        if errors:
            raise RewardValidationError(errors)
        self.code = code
        self.timeout_s = float(timeout_s)
        self.memory_mb = memory_mb
        self.max_components = int(max_components)
        self.startup_timeout_s = float(startup_timeout_s)
        self.restart = restart
        self._ctx = multiprocessing.get_context(start_method)
        self._proc = None
        self._conn = None
        self._dead_reason: str | None = None
        self._fatal: str | None = None      # the code does not compile in the worker: never restart
        self._layout_key: tuple | None = None
        self._mm: mmap.mmap | None = None
        self._in_views: list[tuple[str, np.ndarray]] = []
        self._out: np.ndarray | None = None
        self._names: tuple[str, ...] = ()
        self._n = 0
        self.calls = 0
        self.restarts = 0

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker now (otherwise the first call does); raises RewardError if it fails."""
        if self._proc is not None and self._proc.is_alive():
            return
        if self._fatal is not None:
            raise RewardError(self._fatal)
        if self._dead_reason is not None and not self.restart:
            raise RewardCrash(f"sandbox worker is dead: {self._dead_reason}")
        if self._dead_reason is not None:
            self.restarts += 1
        self._dead_reason = None
        parent, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=_worker_main, name="prism-reward-sandbox",
                                 args=(child, self.code, self.memory_mb, self.max_components), daemon=True)
        proc.start()
        child.close()
        self._proc, self._conn = proc, parent
        self._layout_key = None
        if not parent.poll(self.startup_timeout_s):
            self._kill(f"worker did not start within {self.startup_timeout_s:.0f} s")
            raise RewardCrash(f"sandbox worker did not start within {self.startup_timeout_s:.0f} s")
        try:
            kind, info = parent.recv()
        except (EOFError, OSError):
            reason = self._exit_reason()
            self._kill(reason)
            raise RewardCrash(reason) from None
        if kind != "ready":
            self._kill(str(info))
            self._fatal = str(info)       # the code itself does not compile: restarting won't help
            raise RewardError(str(info))

    def _exit_reason(self) -> str:
        proc = self._proc
        if proc is None:
            return "sandbox worker is not running"
        proc.join(1.0)
        code = proc.exitcode
        if code is not None and code < 0:
            try:
                import signal
                sig = signal.Signals(-code).name
            except (ValueError, ImportError):
                sig = str(-code)
            return f"sandbox worker died (killed by signal {sig}; memory or CPU limit?)"
        if code == 1:
            from prism.personalize.executors import worker_death_message
            return worker_death_message("sandbox worker", code)
        return f"sandbox worker died (exit code {code})"

    def _kill(self, reason: str) -> None:
        self._dead_reason = reason
        proc, conn = self._proc, self._conn
        self._proc = self._conn = None
        if proc is not None and proc.is_alive():
            proc.kill()
        if proc is not None:
            proc.join(5.0)
        if conn is not None:
            conn.close()
        self._release_views()
        self._layout_key = None

    def _release_views(self) -> None:
        self._in_views = []
        self._out = None
        if self._mm is not None:
            try:
                self._mm.close()
            except BufferError:
                pass
            self._mm = None

    def close(self) -> None:
        """Stop the worker (idempotent)."""
        if self._conn is not None:
            try:
                self._conn.send_bytes(pickle.dumps(("close",)))
            except (OSError, ValueError):
                pass
        proc = self._proc
        if proc is not None:
            proc.join(0.5)
        self._kill("closed")

    def __enter__(self) -> "SandboxedReward":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass

    # -- calls -------------------------------------------------------------------------------
    def _setup_layout(self, arrays: list[tuple[str, np.ndarray]], n: int) -> None:
        specs = []
        off = 0
        for name, a in arrays:
            specs.append((name, a.shape, a.dtype.str, off))
            off = _align(off + a.nbytes)
        out_offset = off
        size = _align(out_offset + (1 + self.max_components) * n * 8, mmap.PAGESIZE)
        shm_dir = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
        fd, path = tempfile.mkstemp(prefix="prism-reward-", dir=shm_dir)
        try:
            os.ftruncate(fd, size)
            mm = mmap.mmap(fd, size)
        finally:
            os.close(fd)
        try:
            self._release_views()
            self._mm = mm
            self._in_views = [(name, np.ndarray(shape, dtype=np.dtype(dt), buffer=mm, offset=o))
                              for name, shape, dt, o in specs]
            self._out = np.ndarray((1 + self.max_components, n), dtype=np.float64, buffer=mm,
                                   offset=out_offset)
            self._send(pickle.dumps(("layout", path, specs, n, out_offset, size)))
            if self._wait(self.startup_timeout_s, "setting up shared memory") != b"l":
                raise RewardCrash("sandbox worker did not acknowledge the shared-memory layout")
        finally:
            os.unlink(path)                 # both sides have it mapped; nothing is left on disk
        self._n = n
        self._names = ()

    def _send(self, payload: bytes) -> None:
        try:
            self._conn.send_bytes(payload)
        except (OSError, ValueError):
            reason = self._exit_reason()
            self._kill(reason)
            raise RewardCrash(reason) from None

    def _wait(self, timeout: float, what: str):
        conn = self._conn
        if not conn.poll(timeout):
            self._kill(f"timed out after {timeout:g} s ({what})")
            raise RewardTimeout(f"reward code timed out after {timeout:g} s ({what}); "
                                f"infinite loop or far too slow? The worker was killed")
        try:
            return conn.recv_bytes()
        except (EOFError, OSError):
            reason = self._exit_reason()
            self._kill(reason)
            raise RewardCrash(reason) from None

    def __call__(self, state: Mapping[str, Any], num_envs: int | None = None
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        if self._proc is None:
            self.start()
        n = _num_envs(state) if num_envs is None else int(num_envs)
        arrays = [(k, np.asarray(v)) for k, v in state.items()]
        key = (n, tuple((k, a.shape, a.dtype.str) for k, a in arrays))
        if key != self._layout_key:
            for k, a in arrays:
                if a.dtype.kind not in "biuf":
                    raise RewardError(f"state field {k!r} has unsupported dtype {a.dtype}")
            self._setup_layout(arrays, n)
            self._layout_key = key
        for (_, view), (_, a) in zip(self._in_views, arrays):
            view[...] = a
        self._send(b"c")
        reply = self._wait(self.timeout_s, "one reward call")
        self.calls += 1
        tag = reply[:1]
        if tag == b"e":
            raise RewardError(reply[1:].decode("utf-8", "replace"))
        if tag == b"n":
            body = reply[1:].decode()
            self._names = tuple(body.split("\x00")) if body else ()
        elif tag != b"o":
            raise RewardCrash(f"sandbox worker sent an unexpected reply {reply[:20]!r}")
        k = len(self._names)
        block = self._out[: 1 + k]
        if not np.isfinite(block).all():        # defence in depth: the child validated already
            raise RewardError("sandbox worker returned non-finite values")
        reward = block[0].copy()
        comps = {name: block[1 + i].copy() for i, name in enumerate(self._names)}
        return reward, comps


@dataclass
class TrialResult:
    """Outcome of :func:`trial_run`. ``stage``: ok | validation | compile | runtime | timeout | crash."""
    ok: bool
    stage: str
    reason: str = ""
    errors: list[str] = field(default_factory=list)
    component_names: list[str] = field(default_factory=list)
    reward_min: float = float("nan")
    reward_mean: float = float("nan")
    reward_max: float = float("nan")
    call_s: float = 0.0                 # slowest call (wall clock, including the IPC round trip)
    num_calls: int = 0


def trial_run(code: str, sample_state: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
              timeout_s: float = 5.0, memory_mb: float | None = DEFAULT_MEMORY_MB, *,
              start_method: str = "spawn", startup_timeout_s: float = 60.0) -> TrialResult:
    """Vet a candidate once, in a killable child process with limits, before training with it.

    ``sample_state``: one state dict, a list of them, or None for two states from
    :func:`make_sample_state` (8 envs and 1 env, to catch code that hard-codes num_envs).
    ``timeout_s`` bounds each call (the child's start-up has its own ``startup_timeout_s``);
    ``memory_mb`` is the address space the code may allocate beyond the child's start-up size.
    Never raises for a faulty candidate: the reason is in the returned :class:`TrialResult`.
    """
    errors = validate_source(code)
    if errors:
        return TrialResult(False, "validation", "; ".join(errors), errors=errors)
    if sample_state is None:
        states: list[Mapping[str, Any]] = [make_sample_state(8, seed=0), make_sample_state(1, seed=1)]
    elif isinstance(sample_state, Mapping):
        states = [sample_state]
    else:
        states = list(sample_state)
    sandbox = SandboxedReward(code, timeout_s=timeout_s, memory_mb=memory_mb, start_method=start_method,
                              startup_timeout_s=startup_timeout_s, restart=False)
    rewards = []
    names: list[str] = []
    slowest = 0.0
    try:
        try:
            sandbox.start()
        except RewardCrash as e:
            return TrialResult(False, "crash", str(e), errors=[str(e)])
        except RewardError as e:
            stage = "compile"
            return TrialResult(False, stage, str(e), errors=[str(e)])
        for st in states:
            t0 = time.perf_counter()
            try:
                reward, comps = sandbox(st)
            except RewardTimeout as e:
                return TrialResult(False, "timeout", str(e), errors=[str(e)], num_calls=len(rewards))
            except RewardCrash as e:
                return TrialResult(False, "crash", str(e), errors=[str(e)], num_calls=len(rewards))
            except RewardError as e:
                return TrialResult(False, "runtime", str(e), errors=[str(e)], num_calls=len(rewards))
            slowest = max(slowest, time.perf_counter() - t0)
            rewards.append(reward)
            names = list(comps)
    finally:
        sandbox.close()
    allr = np.concatenate(rewards) if rewards else np.zeros(0)
    return TrialResult(True, "ok", "", component_names=names,
                       reward_min=float(allr.min()) if allr.size else float("nan"),
                       reward_mean=float(allr.mean()) if allr.size else float("nan"),
                       reward_max=float(allr.max()) if allr.size else float("nan"),
                       call_s=slowest, num_calls=len(rewards))


# ----------------------------------------------------------------------------------------------
# sample states
# ----------------------------------------------------------------------------------------------

def field_shape(shape: str) -> tuple[int, ...]:
    """'(3,)' -> (3,), '()' -> () (the StateField.shape notation)."""
    inner = shape.strip().strip("()")
    return tuple(int(p) for p in inner.split(",") if p.strip())


def _quat_to_up(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)


def make_sample_state(num_envs: int = 8, seed: int = 0) -> dict[str, np.ndarray]:
    """A plausible random state dict: every field of STATE_FIELDS, shape (num_envs, *field_shape), float64.

    Values are physically consistent where cheap (eef_to_cube = cube_pos - eef_pos, cube_tilt from
    cube_quat, cube_height from cube_pos, grasped from contacts and the gripper command, ...).
    Fields this function does not know are filled with standard-normal noise of the right shape.
    """
    n = int(num_envs)
    rng = np.random.default_rng(seed)
    s: dict[str, np.ndarray] = {}
    horizon = 200.0
    s["eef_pos"] = np.stack([rng.uniform(0.3, 0.7, n), rng.uniform(-0.25, 0.25, n),
                             rng.uniform(TABLE_Z + 0.02, TABLE_Z + 0.4, n)], axis=-1)
    q = np.array([0.0, 1.0, 0.0, 0.0]) + rng.normal(0, 0.05, (n, 4))
    s["eef_quat"] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    s["eef_linvel"] = rng.normal(0, 0.1, (n, 3))
    s["gripper_opening"] = rng.uniform(0.0, 0.08, n)
    s["gripper_cmd"] = rng.uniform(-1.0, 1.0, n)
    lifted = rng.random(n) < 0.4
    cube_z = TABLE_Z + CUBE_HALF + np.where(lifted, rng.uniform(0.0, 0.25, n), 0.0)
    s["cube_pos"] = np.stack([rng.uniform(0.35, 0.65, n), rng.uniform(-0.2, 0.2, n), cube_z], axis=-1)
    axis = rng.normal(0, 1, (n, 3))
    axis[:, 2] = 0.0
    axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-9)
    angle = np.where(rng.random(n) < 0.7, rng.uniform(0, 0.3, n), rng.uniform(0, np.pi, n))
    cq = np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], axis=-1)
    s["cube_quat"] = cq
    s["cube_linvel"] = rng.normal(0, 0.05, (n, 3))
    s["cube_angvel"] = rng.normal(0, 0.2, (n, 3))
    up = _quat_to_up(cq)
    s["cube_up"] = up
    s["cube_tilt"] = np.arccos(np.clip(up[:, 2], -1.0, 1.0))
    s["max_tilt"] = s["cube_tilt"] + rng.uniform(0, 0.3, n)
    s["cube_height"] = s["cube_pos"][:, 2] - TABLE_Z
    s["finger_contacts"] = rng.integers(0, 3, n).astype(np.float64)
    s["grasped"] = ((s["finger_contacts"] == 2) & (s["gripper_cmd"] > 0)).astype(np.float64)
    s["target_pos"] = np.stack([rng.uniform(0.4, 0.6, n), rng.uniform(-0.25, 0.25, n),
                                np.full(n, TABLE_Z)], axis=-1)
    s["cupboard_pos"] = np.array([0.55, 0.35, TABLE_Z + 0.15]) + rng.normal(0, 0.01, (n, 3))
    s["goal_pos"] = s["target_pos"].copy()
    inside = np.all(np.abs(s["cube_pos"] - (s["cupboard_pos"] + [0, 0, 0.05])) < [0.1, 0.1, 0.08], axis=-1)
    s["cube_in_cupboard"] = inside.astype(np.float64)
    s["eef_to_cube"] = s["cube_pos"] - s["eef_pos"]
    s["cube_to_target"] = s["target_pos"] - s["cube_pos"]
    s["joint_pos"] = rng.uniform(-2.0, 2.0, (n, 7))
    s["joint_vel"] = rng.normal(0, 0.5, (n, 7))
    s["action"] = rng.uniform(-1, 1, (n, 7))
    s["prev_action"] = rng.uniform(-1, 1, (n, 7))
    s["step"] = rng.integers(0, int(horizon), n).astype(np.float64)
    s["horizon"] = np.full(n, horizon)
    out: dict[str, np.ndarray] = {}
    for f in STATE_FIELDS:
        shape = (n,) + field_shape(f.shape)
        arr = s.get(f.name)
        if arr is None or arr.shape != shape:
            arr = rng.normal(0, 1, shape)
        out[f.name] = np.ascontiguousarray(arr, dtype=np.float64)
    return out


# ----------------------------------------------------------------------------------------------
# benchmark: python -m prism.personalize.sandbox [--envs 256] [--calls 2000]
# ----------------------------------------------------------------------------------------------

_BENCH_CODE = '''
def compute_reward(state):
    d = np.linalg.norm(state["eef_to_cube"], axis=-1)
    reach = 1.0 - np.tanh(5.0 * d)
    lift = np.clip(state["cube_height"] - 0.025, 0.0, 0.2) * 5.0
    return reach + lift, {"reach": reach, "lift": lift}
'''


def _bench(num_envs: int, calls: int) -> dict[str, float]:
    state = make_sample_state(num_envs, seed=0)
    fn = compile_reward(_BENCH_CODE)
    for _ in range(50):
        fn(state)
    t0 = time.perf_counter()
    for _ in range(calls):
        fn(state)
    inproc = (time.perf_counter() - t0) / calls
    with SandboxedReward(_BENCH_CODE) as sb:
        for _ in range(50):
            sb(state)
        t0 = time.perf_counter()
        for _ in range(calls):
            sb(state)
        isolated = (time.perf_counter() - t0) / calls
    return {"num_envs": num_envs, "fields": len(state), "in_process_us": inproc * 1e6,
            "sandboxed_us": isolated * 1e6, "overhead_us": (isolated - inproc) * 1e6}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Measure the per-call overhead of SandboxedReward.")
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args(argv)
    r = _bench(args.envs, args.calls)
    print(f"{r['num_envs']} envs x {r['fields']} fields: in-process {r['in_process_us']:.1f} us/call, "
          f"sandboxed {r['sandboxed_us']:.1f} us/call, overhead {r['overhead_us']:.1f} us/call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
