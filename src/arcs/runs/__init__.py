"""Run folders: config, versions, metrics, checkpoints and results of every run."""

from arcs.runs.folder import RunFolder, read_json, write_json

__all__ = ["RunFolder", "read_json", "write_json"]
