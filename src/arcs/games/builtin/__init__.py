"""Built-in fast disc games in pure numpy: the embedded default and the test bed."""

from arcs.games.builtin.keepout import Pass2D
from arcs.games.builtin.physics import DiscPhysics, DiscWorld
from arcs.games.builtin.sumo import Sumo2D

__all__ = ["DiscPhysics", "DiscWorld", "Pass2D", "Sumo2D"]
