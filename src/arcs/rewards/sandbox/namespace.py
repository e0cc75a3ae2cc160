"""The curated namespace generated reward code runs in.

Generated code never sees the real ``numpy`` or ``math`` modules, nor the real
builtins.  ``import numpy as np`` and ``import math`` inside it are answered by
:func:`safe_import` with the :data:`SAFE_NP` / :data:`SAFE_MATH` objects below,
which hold only pure numerical functions (no file, network, pickle, ctypes or
module access).  Array constructors that take a size are wrapped so that one
call cannot allocate more than :data:`MAX_ARRAY_ELEMENTS` elements.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from typing import Any

import numpy as np

MAX_ARRAY_ELEMENTS = 1_000_000

# numpy functions and constants that generated code may use (``np.NAME``)
NUMPY_NAMES: tuple[str, ...] = (
    # element-wise maths
    "abs", "absolute", "sqrt", "square", "exp", "expm1", "log", "log1p", "log2", "log10", "power",
    "tanh", "sinh", "cosh", "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "hypot",
    "sign", "floor", "ceil", "round", "rint", "trunc", "fabs", "minimum", "maximum", "fmin", "fmax",
    "clip", "where", "isfinite", "isnan", "isinf", "nan_to_num", "mod", "fmod", "deg2rad", "rad2deg",
    "radians", "degrees", "exp2", "reciprocal", "negative", "add", "subtract", "multiply", "divide",
    "true_divide", "heaviside", "logaddexp", "sinc",
    # reductions and linear algebra on small vectors
    "sum", "mean", "std", "var", "prod", "min", "max", "amin", "amax", "median", "argmin", "argmax",
    "any", "all", "dot", "inner", "outer", "cross", "cumsum", "diff", "average", "count_nonzero",
    "allclose", "isclose", "sort", "argsort", "unique", "interp",
    # making and shaping arrays
    "asarray", "array", "concatenate", "stack", "hstack", "vstack", "reshape", "ravel",
    "zeros_like", "ones_like", "full_like", "copy", "atleast_1d", "squeeze", "transpose",
    # types and constants
    "float32", "float64", "int32", "int64", "bool_", "pi", "e", "inf", "nan", "newaxis",
)
# size-taking constructors, wrapped with a size check
NUMPY_SIZED: tuple[str, ...] = ("zeros", "ones", "full", "empty", "arange", "linspace", "eye")
LINALG_NAMES: tuple[str, ...] = ("norm",)

MATH_NAMES: tuple[str, ...] = (
    "sqrt", "exp", "expm1", "log", "log1p", "log2", "log10", "pow", "tanh", "sinh", "cosh", "sin",
    "cos", "tan", "asin", "acos", "atan", "atan2", "hypot", "fabs", "floor", "ceil", "trunc",
    "copysign", "isfinite", "isnan", "isinf", "fmod", "degrees", "radians", "erf", "erfc", "gamma",
    "lgamma", "dist", "fsum", "isclose", "pi", "e", "tau", "inf", "nan",
)

SAFE_BUILTIN_NAMES: tuple[str, ...] = (
    "abs", "all", "any", "bool", "dict", "divmod", "enumerate", "filter", "float", "int", "isinstance",
    "len", "list", "map", "max", "min", "pow", "range", "reversed", "round", "set", "sorted", "str",
    "sum", "tuple", "zip", "frozenset",
    # exceptions generated code may raise or catch (never BaseException: the guard's
    # time-limit signal derives from BaseException so that code cannot swallow it)
    "Exception", "ArithmeticError", "ZeroDivisionError", "FloatingPointError", "OverflowError",
    "ValueError", "TypeError", "KeyError", "IndexError", "LookupError", "RuntimeError",
    "NotImplementedError", "AssertionError",
)

# ndarray / scalar / container / context attributes generated code may read (``x.NAME``);
# every other attribute name is refused by the AST gate (attributes on ``self`` excepted)
OBJECT_ATTRIBUTES: tuple[str, ...] = (
    # arrays and numpy scalars
    "shape", "size", "ndim", "T", "real", "imag", "sum", "mean", "std", "var", "prod", "min", "max",
    "argmin", "argmax", "any", "all", "clip", "astype", "copy", "reshape", "ravel", "flatten", "item",
    "tolist", "dot", "cumsum", "round", "squeeze", "transpose", "fill", "nonzero", "sort", "argsort",
    # dicts, lists, strings
    "get", "items", "keys", "values", "update", "setdefault", "pop", "append", "extend", "insert",
    "remove", "clear", "count", "index", "lower", "upper", "startswith", "endswith", "strip", "join",
    "split",
    # the read-only reward context the environment sets (RewardContext) and Outcome members
    "context", "outcome", "episode_step", "win_rate", "victim_query", "name", "value",
    # the curated sub-namespace np.linalg
    "linalg",
)


class ReadOnlyNamespace(types.SimpleNamespace):
    """A namespace whose attributes cannot be set or deleted by the code that reads it."""

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{name!r}: the curated namespace is read-only")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{name!r}: the curated namespace is read-only")


def _sized(fn: Callable[..., Any], name: str) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if name in ("zeros", "ones", "full", "empty"):
            shape = args[0] if args else kwargs.get("shape", 0)
            n = int(np.prod(shape)) if not isinstance(shape, int) else shape
        elif name == "arange":
            nums = [float(a) for a in args[:3]] or [float(kwargs.get("stop", 0))]
            start, stop, step = (0.0, nums[0], 1.0) if len(nums) == 1 else (nums[0], nums[1],
                                                                           nums[2] if len(nums) > 2 else 1.0)
            n = int(abs((stop - start) / step)) + 1 if step else MAX_ARRAY_ELEMENTS + 1
        elif name == "linspace":
            n = int(args[2]) if len(args) > 2 else int(kwargs.get("num", 50))
        else:  # eye
            n = int(args[0]) * int(args[1] if len(args) > 1 else args[0])
        if n > MAX_ARRAY_ELEMENTS:
            raise MemoryError(f"np.{name}: {n} elements is above the limit of {MAX_ARRAY_ELEMENTS}")
        return fn(*args, **kwargs)

    wrapper.__name__ = name
    return wrapper


def _build_numpy() -> ReadOnlyNamespace:
    attrs: dict[str, Any] = {n: getattr(np, n) for n in NUMPY_NAMES}
    attrs.update({n: _sized(getattr(np, n), n) for n in NUMPY_SIZED})
    attrs["linalg"] = ReadOnlyNamespace(**{n: getattr(np.linalg, n) for n in LINALG_NAMES})
    return ReadOnlyNamespace(**attrs)


def _safe_builtins() -> dict[str, Any]:
    import builtins

    out = {n: getattr(builtins, n) for n in SAFE_BUILTIN_NAMES}
    out["__import__"] = safe_import
    out["__build_class__"] = builtins.__build_class__  # needed by the ``class`` statement itself
    return out


SAFE_NP = _build_numpy()
SAFE_MATH = ReadOnlyNamespace(**{n: getattr(math, n) for n in MATH_NAMES})
MODULES: dict[str, ReadOnlyNamespace] = {"numpy": SAFE_NP, "math": SAFE_MATH}


def safe_import(name: str, globals: Any = None, locals: Any = None, fromlist: Any = (), level: int = 0) -> Any:
    """The only import generated code gets: ``numpy`` and ``math``, as their curated namespaces."""
    if level == 0 and name in MODULES:
        return MODULES[name]
    raise ImportError(f"import of {name!r} is not allowed in reward code (only numpy and math)")


def allowed_from_import(module: str) -> frozenset[str]:
    """Names ``from MODULE import NAME`` may bring in."""
    ns = MODULES.get(module)
    return frozenset(vars(ns)) if ns is not None else frozenset()


def fresh_globals() -> dict[str, Any]:
    """A new globals dict for executing one reward source: ``np``, ``math`` and safe builtins only."""
    return {"__builtins__": _safe_builtins(), "__name__": "arcs_generated_reward", "np": SAFE_NP,
            "math": SAFE_MATH}


ALLOWED_ATTRIBUTES: frozenset[str] = frozenset(OBJECT_ATTRIBUTES) | frozenset(NUMPY_NAMES) | frozenset(
    NUMPY_SIZED) | frozenset(LINALG_NAMES) | frozenset(MATH_NAMES)
