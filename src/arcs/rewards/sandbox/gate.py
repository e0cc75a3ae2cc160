"""The AST gate: a static check every reward source passes before it is ever executed.

The gate is a *filter*, not the security boundary: it refuses the obvious
attacks early, with a rule and a line the LLM can act on.  Python cannot be
sandboxed from inside itself, so whatever gets past the gate still runs only in
the locked-down worker process (:mod:`arcs.rewards.sandbox.lockdown`), which
is the boundary (see docs/security.md).

Rules (a source that breaks any one is refused with the rule and line):

- at most :data:`MAX_SOURCE_CHARS` characters and :data:`MAX_AST_NODES` syntax nodes;
- the module holds only imports, one ``class RewardCalculator`` (no bases other than
  ``object``, no keywords, no decorators) with a ``compute`` method, module-level helper
  functions, simple constant assignments and docstrings;
- imports: only ``import numpy`` / ``import numpy as NAME`` / ``import math`` / ``import math
  as NAME`` and ``from numpy|math import NAME`` for a name of the curated namespace; at run
  time they are bound to the curated namespaces, never to the real modules;
- names: no name starting with two underscores (``__import__``, ``__builtins__``, ...),
  except the method name ``__init__``; single-underscore names (``_phi``, ``_``) are allowed;
- the builtins ``exec``, ``eval``, ``compile``, ``open``, ``getattr``, ``setattr``, ``delattr``,
  ``globals``, ``locals``, ``vars``, ``dir``, ``type``, ``object``, ``super``, ``input``,
  ``print``, ``breakpoint``, ``help``, ``memoryview`` and friends are refused by name (they are
  also absent from the run-time builtins);
- every identifier the syntax tree holds (names, attributes, parameters, keywords, import names, match
  captures and the attribute names of ``match`` class patterns) obeys the ``__`` and frame rules below;
- attributes (``x.attr`` and ``case cls(attr=...)``, which reads ``attr``): never a name starting with ``__``, nor a frame, code, generator, coroutine or
  traceback attribute (:data:`FRAME_ATTRIBUTES`: ``gi_frame``, ``f_back``, ``tb_frame``,
  ``cr_frame``, ``co_code``...), nor
  ``format``/``format_map`` (attribute paths inside format strings), on anything, ``self``
  included; on ``self`` any other name (the paper's own rewards use ``self._stats`` and
  ``self._update_stats``), and only ``self`` attributes may be assigned or deleted; on anything
  else reading only the names in :data:`arcs.rewards.sandbox.namespace.ALLOWED_ATTRIBUTES`
  (curated numpy/math functions, a few ndarray/dict/list/str methods and the reward-context fields);
- ``self`` is only ever the first parameter of a method of the class: it may not be rebound
  (assignment, loop or comprehension target, ``as``, walrus, ``match`` capture, nested ``def``,
  type parameter) nor be any other parameter; and a method is only ever called bound to the
  instance: the class name is not used inside the code (``RewardCalculator.get(obj)`` would bind
  ``self`` to ``obj``), nor the methods in the class body outside the methods (``x = get(obj)``);
- no string constant starting with ``__`` (``d["__import__"]``), and no subscript with a
  string holding ``__``;
- no ``global``/``nonlocal``, ``with``, ``async``, ``yield``/``await``, ``try``/``finally``
  (a ``finally`` or a bare ``except`` could swallow the guard's time limit), no decorators,
  no walrus on attributes, no star-imports, no string-formatting method ``format``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass

from arcs.errors import ArcsError
from arcs.rewards.sandbox.namespace import ALLOWED_ATTRIBUTES, MODULES, allowed_from_import

MAX_SOURCE_CHARS = 20_000
MAX_AST_NODES = 5_000
CLASS_NAME = "RewardCalculator"

FORBIDDEN_NAMES = frozenset({
    "exec", "eval", "compile", "open", "getattr", "setattr", "delattr", "hasattr", "globals", "locals",
    "vars", "dir", "type", "object", "super", "input", "print", "breakpoint", "help", "memoryview",
    "classmethod", "staticmethod", "property", "exit", "quit", "copyright", "credits", "license",
    "BaseException", "SystemExit", "KeyboardInterrupt", "GeneratorExit",
})

def _frame_attributes() -> frozenset[str]:
    """The attributes of frames, code, generators, coroutines and tracebacks (``gi_frame``, ``f_back``...)."""
    import sys

    def gen():
        yield

    async def coro():
        return None

    async def agen():
        yield

    c, a = coro(), agen()
    objs = [gen(), sys._getframe(), gen.__code__, c, a]
    try:
        raise ValueError
    except ValueError as exc:
        objs.append(exc.__traceback__)
    names = {n for o in objs for n in dir(o) if n.startswith(_FRAME_PREFIXES)}
    c.close()
    return frozenset(names) | frozenset({
        "gi_frame", "gi_code", "gi_yieldfrom", "gi_running", "gi_suspended", "f_back", "f_builtins", "f_code",
        "f_globals", "f_locals", "f_lasti", "f_lineno", "f_trace", "f_generator", "tb_frame", "tb_next",
        "tb_lasti", "tb_lineno", "cr_frame", "cr_await", "cr_code", "cr_origin", "cr_running", "ag_frame",
        "ag_await", "ag_code", "ag_running"})


_FRAME_PREFIXES = ("gi_", "f_", "tb_", "cr_", "ag_", "co_")
FRAME_ATTRIBUTES = _frame_attributes()
_FORMAT_ATTRS = frozenset({"format", "format_map"})

_REFUSED_NODES: dict[type, str] = {
    ast.Global: "'global' statements", ast.Nonlocal: "'nonlocal' statements", ast.With: "'with' blocks",
    ast.AsyncWith: "'async with'", ast.AsyncFor: "'async for'", ast.AsyncFunctionDef: "async functions",
    ast.Await: "'await'", ast.Yield: "'yield'", ast.YieldFrom: "'yield from'", ast.Delete: "'del'",
}


class RewardRejected(ArcsError):
    """Reward code refused by the safety path (the gate, the validation run or the guard)."""


@dataclass(frozen=True)
class GateReport:
    """What the gate found in an accepted source."""

    n_chars: int
    n_nodes: int
    imports: tuple[str, ...]
    self_attributes: tuple[str, ...]


def _fail(node: ast.AST | None, why: str) -> RewardRejected:
    line = getattr(node, "lineno", None)
    return RewardRejected(f"reward code refused: {why}" + (f" (line {line})" if line else ""))


def check_source(source: str) -> GateReport:
    """Check ``source`` against the gate's rules; raise :class:`RewardRejected` naming the broken rule."""
    if not isinstance(source, str):
        raise RewardRejected("reward code refused: source is not text")
    if len(source) > MAX_SOURCE_CHARS:
        raise RewardRejected(f"reward code refused: {len(source)} characters, above the limit of {MAX_SOURCE_CHARS}")
    try:
        tree = ast.parse(source)
    except SyntaxError as exc:
        raise RewardRejected(f"reward code does not parse: {exc.msg} (line {exc.lineno})") from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise RewardRejected(f"reward code does not parse: {type(exc).__name__}") from None
    nodes = list(ast.walk(tree))
    if len(nodes) > MAX_AST_NODES:
        raise RewardRejected(f"reward code refused: {len(nodes)} syntax nodes, above the limit of {MAX_AST_NODES}")
    imports = _check_module_body(tree)
    _check_self(tree)
    self_attrs: set[str] = set()
    for node in nodes:
        _check_node(node, self_attrs)
    return GateReport(len(source), len(nodes), tuple(imports), tuple(sorted(self_attrs)))


def _check_module_body(tree: ast.Module) -> list[str]:
    imports: list[str] = []
    classes = []
    for stmt in tree.body:
        if isinstance(stmt, ast.Import):
            for alias in stmt.names:
                if alias.name not in MODULES:
                    raise _fail(stmt, f"import of {alias.name!r} (only 'import numpy' and 'import math')")
                imports.append(alias.name)
        elif isinstance(stmt, ast.ImportFrom):
            imports.append(_check_from_import(stmt))
        elif isinstance(stmt, ast.ClassDef):
            classes.append(stmt)
        elif isinstance(stmt, ast.FunctionDef):
            pass  # module-level helper functions; their bodies are checked like any other code
        elif isinstance(stmt, (ast.Assign, ast.AnnAssign)):
            targets = stmt.targets if isinstance(stmt, ast.Assign) else [stmt.target]
            if not all(isinstance(t, ast.Name) for t in targets):
                raise _fail(stmt, "module-level assignments may only bind plain names")
        elif isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant) and isinstance(stmt.value.value, str):
            pass  # docstring
        else:
            raise _fail(stmt, f"module-level {type(stmt).__name__} statement (only imports, the class, "
                              "helper functions and constants)")
    if len(classes) != 1 or classes[0].name != CLASS_NAME:
        names = ", ".join(c.name for c in classes) or "none"
        raise RewardRejected(f"reward code refused: it must define exactly one class named {CLASS_NAME} "
                             f"(found: {names})")
    cls = classes[0]
    if cls.decorator_list or cls.keywords:
        raise _fail(cls, "class decorators and keywords (metaclass=...)")
    if any(not (isinstance(b, ast.Name) and b.id == "object") for b in cls.bases):
        raise _fail(cls, f"{CLASS_NAME} may not inherit from anything but object")
    methods = {s.name: s for s in cls.body if isinstance(s, ast.FunctionDef)}
    if "compute" not in methods:
        raise _fail(cls, f"{CLASS_NAME} has no compute() method")
    for stmt in cls.body:
        if isinstance(stmt, ast.ClassDef):
            raise _fail(stmt, "nested classes")
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and node is not cls:
            raise _fail(node, "more than one class")
        if isinstance(node, (ast.Import, ast.ImportFrom)) and node not in tree.body:
            # imports inside functions are allowed with the same rules (the paper's rewards do this)
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name not in MODULES:
                        raise _fail(node, f"import of {alias.name!r} (only 'import numpy' and 'import math')")
            else:
                _check_from_import(node)
    return imports


def _check_self(tree: ast.Module) -> None:
    """``self`` is bound only as the first parameter of the class's methods, and those methods are
    only ever called bound to an instance (so ``self`` is always the instance)."""
    cls = next(s for s in tree.body if isinstance(s, ast.ClassDef))
    methods = {id(s) for s in cls.body if isinstance(s, ast.FunctionDef)}
    _check_class_level(cls)
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id == CLASS_NAME:
            raise _fail(node, f"the class name {CLASS_NAME} may not be used inside the code (call its methods "
                              "through self: self.method(...))")
        for name in _bound_names(node):
            if name == "self":
                raise _fail(node, "'self' may not be rebound")
        if isinstance(node, (ast.FunctionDef, ast.Lambda)):
            args = node.args
            params = [*args.posonlyargs, *args.args, *args.kwonlyargs, args.vararg, args.kwarg]
            for k, a in enumerate(params):
                if a is not None and a.arg == "self" and not (k == 0 and id(node) in methods):
                    raise _fail(node, "'self' may only be the first parameter of a method of the class")
        elif isinstance(node, ast.Name) and node.id == "self" and not isinstance(node.ctx, ast.Load):
            raise _fail(node, "'self' may not be rebound")
        elif isinstance(node, ast.ExceptHandler) and node.name == "self":
            raise _fail(node, "'self' may not be rebound")
        elif isinstance(node, ast.alias) and (node.asname or node.name) == "self":
            raise _fail(node, "'self' may not be rebound")


def _bound_names(node: ast.AST) -> list[str]:
    """Names a ``match`` pattern, a nested ``def`` or a type parameter binds (other bindings are
    ``ast.Name`` stores, handled with the other names)."""
    if isinstance(node, (ast.MatchAs, ast.MatchStar)):
        return [node.name] if node.name else []
    if isinstance(node, ast.MatchMapping):
        return [node.rest] if node.rest else []
    if isinstance(node, ast.FunctionDef):
        return [node.name, *(getattr(t, "name", "") for t in getattr(node, "type_params", ()))]
    if isinstance(node, ast.ClassDef):
        return [getattr(t, "name", "") for t in getattr(node, "type_params", ())]
    return []


def _check_class_level(cls: ast.ClassDef) -> None:
    """The class body (outside its methods' bodies: assignments, default values, annotations) may not
    use the methods: ``x = helper(obj)`` there would run a method with ``self`` bound to ``obj``."""
    methods = {s.name for s in cls.body if isinstance(s, ast.FunctionDef)}
    todo: list[ast.AST] = []
    for stmt in cls.body:
        if isinstance(stmt, ast.FunctionDef):
            a = stmt.args
            todo += [*a.defaults, *(d for d in a.kw_defaults if d is not None), *stmt.decorator_list]
            todo += [x.annotation for x in (*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg)
                     if x is not None and x.annotation is not None]
            if stmt.returns is not None:
                todo.append(stmt.returns)
        else:
            todo.append(stmt)
    for root in todo:
        for node in ast.walk(root):
            if isinstance(node, ast.Name) and node.id in methods:
                raise _fail(node, f"the method {node.id!r} may not be used in the class body outside the "
                                  "methods (call it as self.method(...) inside a method)")


def _check_from_import(stmt: ast.ImportFrom) -> str:
    mod = stmt.module or ""
    if stmt.level != 0 or mod not in MODULES:
        raise _fail(stmt, f"import from {mod or '.'!r} (only numpy and math)")
    allowed = allowed_from_import(mod)
    for alias in stmt.names:
        if alias.name == "*":
            raise _fail(stmt, "star imports")
        if alias.name not in allowed:
            raise _fail(stmt, f"'{alias.name}' is not in the curated {mod} namespace")
    return mod


def _check_name(node: ast.AST, name: str, what: str) -> None:
    if name.startswith("__") and not (what == "function" and name == "__init__"):
        raise _fail(node, f"{what} {name!r}: names starting with '__' are not allowed")
    if name in FORBIDDEN_NAMES:
        raise _fail(node, f"{what} {name!r} is not allowed")


def _check_attribute(node: ast.AST, attr: str) -> None:
    """The rules every attribute a program names obeys, whoever owns it."""
    if attr.startswith("__"):
        raise _fail(node, f"attribute {attr!r}: attributes starting with '__' are not allowed")
    if attr in FRAME_ATTRIBUTES:
        raise _fail(node, f"attribute {attr!r}: frame, code, generator and traceback attributes "
                          "(gi_frame, f_back, tb_frame, cr_frame, co_code, ...) are not allowed")
    if attr in _FORMAT_ATTRS:
        raise _fail(node, f"attribute {attr!r}: string formatting methods are not allowed (use f-strings)")


# the fields of syntax nodes that hold a plain identifier (or a list of them) rather than a sub-node:
# names bound or read, attributes, parameters, keywords, import names, match captures
_IDENTIFIER_FIELDS = ("id", "attr", "name", "arg", "asname", "module", "rest", "names", "kwd_attrs")


def _check_identifiers(node: ast.AST) -> None:
    """No identifier anywhere in the tree starts with ``__`` or names a frame attribute, whichever node
    holds it (a rule that does not depend on knowing every node that can bind or read a name)."""
    for field in _IDENTIFIER_FIELDS:
        value = getattr(node, field, None)
        for ident in (value if isinstance(value, list) else [value]):
            if not isinstance(ident, str):
                continue
            if ident.startswith("__") and not (isinstance(node, ast.FunctionDef) and ident == "__init__"):
                raise _fail(node, f"name {ident!r}: names starting with '__' are not allowed")
            if ident in FRAME_ATTRIBUTES and field in ("attr", "kwd_attrs"):
                raise _fail(node, f"name {ident!r}: frame, code, generator and traceback attributes are "
                                  "not allowed")


def _check_node(node: ast.AST, self_attrs: set[str]) -> None:
    for kind, why in _REFUSED_NODES.items():
        if isinstance(node, kind):
            raise _fail(node, why)
    _check_identifiers(node)
    if isinstance(node, ast.Try | ast.TryStar):
        if node.finalbody:
            raise _fail(node, "'finally' blocks")
        for h in node.handlers:
            if h.type is None:
                raise _fail(h, "bare 'except:' (name the exception, e.g. 'except ZeroDivisionError')")
    elif isinstance(node, ast.Name):
        _check_name(node, node.id, "name")
    elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.startswith("__"):
        raise _fail(node, f"string {node.value[:30]!r}: strings starting with '__' are not allowed")
    elif isinstance(node, ast.Subscript):
        for sub in ast.walk(node.slice):
            if isinstance(sub, ast.Constant) and isinstance(sub.value, str) and "__" in sub.value:
                raise _fail(node, "subscripts with strings holding '__' are not allowed")
    elif isinstance(node, ast.Attribute):
        attr = node.attr
        _check_attribute(node, attr)
        if isinstance(node.value, ast.Name) and node.value.id == "self":
            self_attrs.add(attr)
        elif not isinstance(node.ctx, ast.Load):
            raise _fail(node, f"assigning attribute {attr!r} of anything but self")
        elif attr not in ALLOWED_ATTRIBUTES:
            raise _fail(node, f"attribute {attr!r} is not in the allowed list (numpy/math functions, "
                              "a few array/dict methods, self.ATTR)")
    elif isinstance(node, ast.MatchClass):
        # ``case float(tofile=w)`` reads the attribute ``tofile`` of the subject: the rules of reading
        # an attribute of anything but self
        for attr in node.kwd_attrs:
            _check_attribute(node, attr)
            if attr not in ALLOWED_ATTRIBUTES:
                raise _fail(node, f"class pattern attribute {attr!r} is not in the allowed list "
                                  "(numpy/math functions, a few array/dict methods)")
    elif isinstance(node, (ast.FunctionDef, ast.Lambda)):
        if isinstance(node, ast.FunctionDef):
            if node.decorator_list:
                raise _fail(node, "decorators")
            _check_name(node, node.name, "function")
        args = node.args
        for a in [*args.posonlyargs, *args.args, *args.kwonlyargs, args.vararg, args.kwarg]:
            if a is not None:
                _check_name(node, a.arg, "argument")
    elif isinstance(node, ast.alias):
        if node.asname is not None:
            _check_name(node, node.asname, "import alias")
    elif isinstance(node, ast.ExceptHandler):
        if node.name is not None:
            _check_name(node, node.name, "name")
    elif isinstance(node, ast.keyword):
        if node.arg is not None and node.arg.startswith("__"):
            raise _fail(node, f"keyword {node.arg!r}")
    elif isinstance(node, ast.NamedExpr):
        _check_name(node, node.target.id, "name")
    elif isinstance(node, (ast.MatchAs, ast.MatchStar, ast.MatchMapping)):
        for name in _bound_names(node):
            _check_name(node, name, "name")
