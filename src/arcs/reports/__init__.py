"""Run reports: Markdown pages and PNG plots written into run folders (used by methods and commands)."""
