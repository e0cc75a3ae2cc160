"""arcs: black-box adversarial policy training (ARCS and its baselines)."""

__version__ = "0.2.0"
