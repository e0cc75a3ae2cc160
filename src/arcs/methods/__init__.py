"""Attack methods (baselines, AR, ARCS and the CS variants), registered by name."""

from arcs.methods import ar, arcs_method, baselines, cs  # noqa: F401  (registers the methods)
from arcs.methods.registry import METHODS, Method, register_method

__all__ = ["METHODS", "Method", "register_method"]
