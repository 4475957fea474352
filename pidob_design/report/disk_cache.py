"""A small on-disk cache of text the report computes the same way every time (typeset equations).

Each entry is one file named by the SHA-256 of everything its text depends on (the caller's
inputs, the versions of the packages that compute it and the source of the module that does),
so a changed input, an upgrade or an edit of the code reads a different entry and the old one is
simply never read again. Entries are written to a temporary file and renamed into place, so a
reader sees a whole entry or none, and two reports building at the same time may both write the
same entry safely. The cache only saves time: an entry that cannot be read or written is
computed again, and the result is the same text either way.

The folder is ``$PIDOB_CACHE_DIR`` when set (an empty value turns the cache off), else
``$XDG_CACHE_HOME/pidob_design`` or ``~/.cache/pidob_design``.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from pidob_design.version import VERSION

__all__ = ["CACHE_ENVIRONMENT", "cache_folder", "cache_key", "cached_text"]

CACHE_ENVIRONMENT = "PIDOB_CACHE_DIR"
"""Environment variable naming the cache folder; empty turns the cache off."""


def cache_folder(kind: str) -> Path | None:
    """The folder of the entries of ``kind`` (such as ``"equations"``), or None when off."""
    chosen = os.environ.get(CACHE_ENVIRONMENT)
    if chosen is not None:
        return Path(chosen) / kind if chosen else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pidob_design" / kind


def cache_key(parts: Sequence[str]) -> str:
    """SHA-256 (hex) of ``parts`` and of the package version, unambiguous in the parts."""
    digest = hashlib.sha256()
    for part in (VERSION, *parts):
        encoded = part.encode("utf-8")
        digest.update(len(encoded).to_bytes(8, "little"))
        digest.update(encoded)
    return digest.hexdigest()


def _read(path: Path, valid: Callable[[str], bool]) -> str | None:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    return text if valid(text) else None


def _write(path: Path, text: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as stream:
                stream.write(text)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
    except OSError:
        pass  # a read-only or full disk only costs the time of computing again


def cached_text(
    kind: str,
    parts: Sequence[str],
    compute: Callable[[], str],
    *,
    valid: Callable[[str], bool] = bool,
) -> str:
    """The text ``compute()`` returns for ``parts``, read from the cache when an entry exists.

    Parameters
    ----------
    kind : str
        Sub-folder of the cache (one per sort of entry).
    parts : sequence of str
        Everything the text depends on besides the package version: inputs, versions of the
        libraries used, the source of the computing module.
    compute : callable
        Produces the text when there is no entry; its exceptions propagate and nothing is
        stored.
    valid : callable
        Check of an entry read back (a truncated or foreign file is computed again).
    """
    folder = cache_folder(kind)
    if folder is None:
        return compute()
    path = folder / f"{cache_key(parts)}.txt"
    text = _read(path, valid)
    if text is None:
        text = compute()
        _write(path, text)
    return text
