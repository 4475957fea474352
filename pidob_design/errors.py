"""Errors that the command line turns into one line on stderr and exit status 2."""

from __future__ import annotations

__all__ = ["DesignError", "MultipleDesignError", "PidobError", "UsageError"]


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


class MultipleDesignError(DesignError):
    """Several independent problems of one design file, reported together.

    Parameters
    ----------
    errors : sequence of DesignError
        Each problem (two or more); ``str()`` gives one line per problem.
    """

    def __init__(self, errors: tuple[DesignError, ...] | list[DesignError]) -> None:
        self.errors = tuple(errors)
        first = self.errors[0]
        super().__init__(first.key, first.message, first.source, first.line)

    def __str__(self) -> str:
        return "\n".join(str(error) for error in self.errors)

    def located(self, source: str | None, line: int | None) -> MultipleDesignError:
        """Return a copy with every problem attributed to ``source`` (and ``line``)."""
        return MultipleDesignError([error.located(source, line) for error in self.errors])


class UsageError(PidobError, ValueError):
    """An argument that cannot be accepted (names the argument); also a ``ValueError``."""
