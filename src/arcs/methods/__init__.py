"""Attack methods (baselines, AR, ARCS and the CS variants), registered by name."""

from arcs.methods import baselines  # noqa: F401  (registers baseline1, baseline2)
from arcs.methods.registry import METHODS, Method, register_method

__all__ = ["METHODS", "Method", "register_method"]
