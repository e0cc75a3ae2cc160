"""A tiny name -> entry registry shared by games, victims, methods and backends."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Generic, TypeVar

from arcs.errors import UnknownNameError

T = TypeVar("T")


@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registered thing: its name, a one-line summary and a loader of the object."""

    name: str
    summary: str
    load: Callable[[], T]
    extra: str | None = None  # the optional-dependency extra it needs, if any


class Registry(Generic[T]):
    """Maps names to entries; unknown names raise with close matches suggested."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry[T]] = {}

    def register(self, name: str, summary: str, load: Callable[[], T], extra: str | None = None) -> None:
        """Add ``name``; registering the same name twice is an error."""
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = Entry(name, summary, load, extra)

    def entry(self, name: str) -> Entry[T]:
        """The entry for ``name`` or an :class:`UnknownNameError` listing the known names."""
        try:
            return self._entries[name]
        except KeyError:
            close = difflib.get_close_matches(name, self._entries, n=3)
            hint = f" Did you mean {', '.join(close)}?" if close else ""
            raise UnknownNameError(
                f"unknown {self.kind} {name!r}.{hint} Known: {', '.join(sorted(self._entries))}."
            ) from None

    def get(self, name: str) -> T:
        """Load the object registered under ``name``."""
        return self.entry(name).load()

    def names(self) -> list[str]:
        return sorted(self._entries)

    def __iter__(self) -> Iterator[Entry[T]]:
        return iter(self._entries[n] for n in self.names())

    def __contains__(self, name: object) -> bool:
        return name in self._entries
