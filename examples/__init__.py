"""Example games and victims for arcs (importable as ``examples.*`` from the repository root)."""
