"""Layer 1: the AST allow-list that reward source must pass before anything of it runs."""
from __future__ import annotations

import ast
import difflib
import math
import typing
from typing import Any

from prism.tasks.state_api import STATE_NAMES

__all__ = [
    "validate_source", "MAX_CHARS", "MAX_RANGE", "REWARD_FILENAME", "SAFE_BUILTINS", "FORBIDDEN_NAMES",
    "NP_ALLOWED", "MATH_ALLOWED", "GENERIC_ATTRS", "ALLOWED_IMPORTS",
]

MAX_CHARS = 20_000          # default bound on the source size
MAX_RANGE = 100_000         # constant range(...) bounds above this are rejected statically
REWARD_FILENAME = "<reward>"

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
    "aiter", "anext", "os", "sys", "subprocess", "builtins", "importlib", "numpy", "typing",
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

# math.<name> that reward code may use: scalar functions of floats and constants.  Left out on
# purpose: the integer functions whose cost grows with their argument (factorial, comb, perm, prod,
# isqrt, gcd, lcm) and those taking iterables.  Names this Python's math lacks are dropped.
_MATH_CONSTANTS = frozenset(n for n in ("pi", "e", "tau", "inf", "nan") if hasattr(math, n))
_MATH_FUNCTIONS = frozenset(n for n in (
    "sqrt", "cbrt", "exp", "exp2", "expm1", "log", "log1p", "log2", "log10", "pow", "sin", "cos",
    "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh",
    "hypot", "fabs", "floor", "ceil", "trunc", "fmod", "remainder", "copysign", "radians",
    "degrees", "isfinite", "isnan", "isinf", "isclose", "erf", "erfc",
) if hasattr(math, n))
MATH_ALLOWED = _MATH_CONSTANTS | _MATH_FUNCTIONS

# the names the namespace provides, and the only attributes each may be used with
_MODULES = {"np": NP_ALLOWED, "math": MATH_ALLOWED}

# attributes allowed on any other object (arrays, dicts, lists)
GENERIC_ATTRS = frozenset({
    "shape", "ndim", "size", "T", "real", "imag",
    "astype", "reshape", "sum", "mean", "max", "min", "std", "var", "prod", "any", "all", "clip",
    "copy", "dot", "item", "flatten", "ravel", "squeeze", "argmax", "argmin", "argsort", "cumsum",
    "cumprod", "round", "transpose", "conj", "nonzero", "sort", "tolist",
    "get", "items", "keys", "values", "append", "extend", "update", "pop", "setdefault", "count",
    "index",
})

# The imports that only name what the namespace already provides; they are removed before the
# code runs.  Names from typing are only usable in annotations, which are removed too.
ALLOWED_IMPORTS = ("import numpy as np", "import math", "from typing import ...",
                   "from __future__ import annotations")
_IMPORT_RULE = ("the only imports accepted are " + ", ".join(f"`{s}`" for s in ALLOWED_IMPORTS)
                + " (np and math are provided without importing; nothing else can be imported)")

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
_IMPORT_NODES = (ast.Import, ast.ImportFrom)
# parts of forbidden statements: the statement itself is reported, these are not reported again
_SILENT_NODES: tuple[type, ...] = tuple(getattr(ast, n) for n in (
    "alias", "excepthandler", "withitem", "match_case", "pattern") if hasattr(ast, n))


# ----------------------------------------------------------------------------------------------
# constant expressions
# ----------------------------------------------------------------------------------------------

def _module_chain(node: ast.Attribute) -> tuple[str, str] | None:
    """('np', 'linalg.norm') for ``np.linalg.norm``; None unless rooted at a provided module name."""
    parts = []
    cur: ast.AST = node
    while isinstance(cur, ast.Attribute):
        parts.append(cur.attr)
        cur = cur.value
    if isinstance(cur, ast.Name) and cur.id in _MODULES:
        return cur.id, ".".join(reversed(parts))
    return None


def _np_chain(node: ast.Attribute) -> str | None:
    """'linalg.norm' for ``np.linalg.norm``; None when the chain is not rooted at the name np."""
    chain = _module_chain(node)
    return chain[1] if chain is not None and chain[0] == "np" else None


def _is_constant_attr(node: ast.AST) -> bool:
    """np.pi, np.e, math.tau, ...: a named numeric constant."""
    if not isinstance(node, ast.Attribute):
        return False
    chain = _module_chain(node)
    return chain in {("np", c) for c in _NP_CONSTANTS} | {("math", c) for c in _MATH_CONSTANTS}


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
        return _is_constant_attr(node)
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, ast.Pow):
            base, exp = node.left, node.right
            base_ok = (isinstance(base, ast.Constant) and isinstance(base.value, (int, float))) or (
                _is_constant_attr(base))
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
        chain = _module_chain(node.func)
        if chain is None:
            return False
        root, name = chain
        if root == "math":                      # scalar in, scalar out: keywords are not needed
            return name in _MATH_FUNCTIONS and not node.keywords and all(
                _is_const_expr(a) for a in node.args)
        if name not in _NP_TOPLEVEL_CALLS:
            return False
        if not all(_is_const_expr(a) for a in node.args):
            return False
        return all(k.arg == "dtype" and isinstance(k.value, ast.Attribute)
                   and _np_chain(k.value) in _NP_DTYPES for k in node.keywords)
    return False


# ----------------------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------------------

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


def _describe_alias(node: ast.Import | ast.ImportFrom, alias: ast.alias) -> str:
    as_part = f" as {alias.asname}" if alias.asname else ""
    if isinstance(node, ast.Import):
        return f"import {alias.name}{as_part}"
    return f"from {'.' * node.level}{node.module or ''} import {alias.name}{as_part}"


class _Validator:
    def __init__(self, tree: ast.Module):
        self.tree = tree
        self.errors: list[str] = []
        self._lines: list[int] = []
        self.parent: dict[int, ast.AST] = {}
        self.nodes: list[ast.AST] = []
        self.typing_names: set[str] = set()      # bound by accepted `from typing import ...`
        self.in_annotation: set[int] = set()     # ids of the nodes inside annotations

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
        self.collect_annotations()
        self.check_module()
        self.check_nodes()
        order = sorted(range(len(self.errors)), key=lambda i: self._lines[i])
        return [self.errors[i] for i in order][:50]

    def collect_annotations(self) -> None:
        for node in self.nodes:
            ann = []
            if isinstance(node, ast.FunctionDef):
                ann.append(node.returns)
            elif isinstance(node, ast.arg):
                ann.append(node.annotation)
            elif isinstance(node, ast.AnnAssign):
                ann.append(node.annotation)
            for a in ann:
                if a is not None:
                    self.in_annotation.update(id(n) for n in ast.walk(a))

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
            elif type(stmt) in _FORBIDDEN_NODE_NAMES or isinstance(stmt, _IMPORT_NODES):
                pass                                   # checked by check_nodes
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

    # -- imports ---------------------------------------------------------------------------
    def check_import(self, node: ast.Import | ast.ImportFrom) -> None:
        """Accept only the imports of :data:`ALLOWED_IMPORTS`; the rest is reported, alias by alias."""
        for alias in node.names:
            what = _describe_alias(node, alias)
            problem = self.import_problem(node, alias)
            if problem is not None:
                self.err(node, f"import statement is not allowed ({what}): {problem}")

    def import_problem(self, node: ast.Import | ast.ImportFrom, alias: ast.alias) -> str | None:
        name, asname = alias.name, alias.asname
        if isinstance(node, ast.Import):
            if name == "numpy" and asname == "np":
                return None
            if name == "math" and asname is None:
                return None
            if name == "numpy":
                return ("numpy may only be imported as `import numpy as np` (np is provided; it "
                        "cannot be renamed)")
            if name == "math":
                return "write `import math` (math is provided; it cannot be renamed)"
            return _IMPORT_RULE
        if node.level == 0 and node.module == "__future__":
            return None if name == "annotations" and asname is None else _IMPORT_RULE
        if node.level == 0 and node.module == "typing":
            if name == "*":
                return "name the types: `from typing import Dict, Tuple`"
            bound = asname or name
            if name.startswith("_") or bound.startswith("_"):
                return "names starting with an underscore are not allowed"
            if not hasattr(typing, name):
                return f"typing has no name {name!r}"
            if bound in _MODULES or bound in FORBIDDEN_NAMES or bound in SAFE_BUILTINS:
                return f"the name {bound!r} is reserved"
            self.typing_names.add(bound)
            return None
        if node.level == 0 and node.module and node.module.split(".")[0] in ("numpy", "math"):
            return f"use {'np' if node.module.startswith('numpy') else 'math'}.<name> instead; " + _IMPORT_RULE
        return _IMPORT_RULE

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
        for node in self.nodes:                     # first, so typing names are known below
            if isinstance(node, _IMPORT_NODES):
                self.check_import(node)

        for node in self.nodes:
            t = type(node)
            if t in _FORBIDDEN_NODE_NAMES:
                self.err(node, f"{_FORBIDDEN_NODE_NAMES[t]} is not allowed")
                continue
            if isinstance(node, _IMPORT_NODES + _SILENT_NODES):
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
                if node.name in _MODULES or node.name in FORBIDDEN_NAMES:
                    self.err(node, f"a function may not be called {node.name!r}")
                self.check_recursion(node)
            elif isinstance(node, ast.arg):
                self.check_identifier(node, node.arg, "parameter name")
                if node.arg in _MODULES or node.arg in FORBIDDEN_NAMES:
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
        if name in _MODULES:
            parent = self.parent.get(id(node))
            if not isinstance(node.ctx, ast.Load):
                self.err(node, f"the name {name!r} may not be assigned")
            elif not (isinstance(parent, ast.Attribute) and parent.value is node):
                example = "np.clip" if name == "np" else "math.sqrt"
                self.err(node, f"{name!r} may only be used as {name}.<function> (e.g. {example}); it "
                               f"cannot be passed around or aliased")
            return
        if isinstance(node.ctx, ast.Load) and name not in bound and name not in SAFE_BUILTINS:
            if name in self.typing_names:
                if id(node) not in self.in_annotation:
                    self.err(node, f"{name!r} (imported from typing) may only be used in annotations")
                return
            self.err(node, f"unknown name {name!r} (available: np, math, your own variables and "
                           f"functions, and the builtins {', '.join(_SAFE_BUILTIN_NAMES)})")

    def check_attribute(self, node: ast.Attribute) -> None:
        if node.attr.startswith("_"):
            self.err(node, f"attribute {node.attr!r} starts with an underscore, which is not allowed")
            return
        if not isinstance(node.ctx, ast.Load):
            self.err(node, f"assigning or deleting attributes ('.{node.attr}') is not allowed")
            return
        parent = self.parent.get(id(node))
        chain = _module_chain(node)
        if chain is not None:
            root, name = chain
            if root == "math":
                if name not in MATH_ALLOWED:
                    self.err(node, f"math.{name} is not allowed (only scalar functions and constants "
                                   f"such as math.sqrt, math.exp, math.atan2, math.pi; use np.<function> "
                                   f"on arrays)")
                return
            inner = isinstance(parent, ast.Attribute) and parent.value is node
            if inner and name in _NP_SUBMODULES:
                return                                  # checked as part of np.linalg.<name>
            if name in _NP_SUBMODULES or name not in NP_ALLOWED:
                self.err(node, f"np.{name} is not allowed (only numeric numpy functions and "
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
