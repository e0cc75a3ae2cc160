"""Import an object named ``package.module:attr`` (from PYTHONPATH), with one-line errors."""

from __future__ import annotations

import importlib
from typing import Any

from arcs.errors import ArcsError


def split_path(path: str, what: str) -> tuple[str, str]:
    """``(module, attr)`` of ``package.module:attr``; anything else is an :class:`ArcsError`."""
    module, sep, attr = path.partition(":")
    if not sep or not module or not attr or ":" in attr:
        raise ArcsError(f"{what} {path!r} must look like package.module:name")
    return module, attr


def import_object(path: str, what: str = "object") -> Any:
    """The object ``attr`` (dots allowed) of module ``module`` for ``path = module:attr``."""
    module_name, attr = split_path(path, what)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if missing and (module_name == missing or module_name.startswith(missing + ".")):
            raise ArcsError(f"cannot import module {module_name!r} for {what} {path!r}: "
                            "put its folder on PYTHONPATH or pip install it") from exc
        raise ArcsError(f"importing {module_name!r} for {what} {path!r} failed: {exc} "
                        "(install what it needs)") from exc
    except ImportError as exc:
        raise ArcsError(f"importing {module_name!r} for {what} {path!r} failed: {exc}") from exc
    obj: Any = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            public = sorted(n for n in vars(module) if not n.startswith("_") and callable(vars(module)[n]))
            hint = f"; it defines {', '.join(public[:8])}" if public else ""
            raise ArcsError(f"module {module_name!r} has no attribute {attr!r} "
                            f"(from {what} {path!r}){hint}") from None
    return obj
