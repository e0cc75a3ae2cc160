"""Where generated reward code runs: in the sandbox worker, or in-process only when the user asked.

By default every piece of generated code runs in the locked-down worker
(:mod:`.client`); where the machine cannot provide it, the run is refused.
``--unsafe-in-process`` (:func:`unsafe_in_process`) lets training run the code
in the trainer's own process behind the in-process guard (:mod:`.guard`), and
the validation run in an unlocked worker; the run's report says so.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

_UNSAFE: list[bool] = [False]

UNSAFE_NOTE = ("generated reward code ran in-process, without an OS boundary (--unsafe-in-process): "
               "only the AST gate and the in-process guard stood between it and this machine")


@contextmanager
def unsafe_in_process(allowed: bool = True) -> Iterator[None]:
    """Within the block, generated code may run without the OS boundary (when ``allowed``)."""
    _UNSAFE.append(bool(allowed) or _UNSAFE[-1])
    try:
        yield
    finally:
        _UNSAFE.pop()


def in_process_allowed() -> bool:
    """Whether ``--unsafe-in-process`` is in force."""
    return _UNSAFE[-1]
