"""Errors that the command line turns into one line on stderr and exit status 2."""

from __future__ import annotations

__all__ = ["DesignError", "PidobError", "UsageError"]


class PidobError(Exception):
    """Base class of every error caused by bad input rather than by a bug."""


class DesignError(PidobError):
    """A design file, preset or ``--set`` override that cannot be accepted.

    Parameters
    ----------
    key : str
        Dotted key path of the offending entry, for example ``"observer.k1"``.
        Empty when the error concerns the whole file.
    message : str
        What is wrong, naming the value where there is one.
    source : str, optional
        File path, preset name or ``--set`` that the value came from.
    line : int, optional
        1-based line in ``source`` where TOML locates the entry.
    """

    def __init__(
        self, key: str, message: str, source: str | None = None, line: int | None = None
    ) -> None:
        self.key = key
        self.message = message
        self.source = source
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = []
        if self.source:
            parts.append(f"{self.source}:{self.line}" if self.line else self.source)
        if self.key:
            parts.append(self.key)
        parts.append(self.message)
        return ": ".join(parts)

    def located(self, source: str | None, line: int | None) -> DesignError:
        """Return a copy of this error attributed to ``source`` and ``line``."""
        return DesignError(self.key, self.message, source or self.source, line or self.line)


class UsageError(PidobError):
    """A command-line argument that cannot be accepted (names the argument)."""
