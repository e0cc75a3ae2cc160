"""Experiment grids: methods x games x seeds, and their tables."""
