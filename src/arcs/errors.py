"""Errors the CLI turns into one-line, actionable messages."""


class ArcsError(Exception):
    """A user-facing error: bad name, bad file, bad value.  The message says what to do."""


class UnknownNameError(ArcsError):
    """A name that no registry knows."""


class RunFolderError(ArcsError):
    """A run folder that cannot be used as asked (exists, missing, incomplete)."""


class VictimError(ArcsError):
    """A victim's own code (a ``py:`` callable) raised while it acted: the run's fault is the victim's."""
