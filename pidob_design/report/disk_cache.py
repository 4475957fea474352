"""A small on-disk cache of what the report computes the same way every time.

Three kinds of entry: text (typeset equations, :func:`cached_text`), frozen result objects
(rotorpy flights and the figures of a section: :func:`cached_object`, or :func:`read_object`
and :func:`store_object` apart) and batches of bytes read and computed together (the drawn
pieces of a printed page, :func:`read_batch`, and :func:`shared_entries`, which computes what
is lacking once among the reports building at the same moment: the equations every report
shows are typeset and drawn by one of them or the other, not by each).

Each entry is one file named by the SHA-256 of everything its text depends on (the caller's
inputs, the versions of the packages that compute it and the source of the module that does),
so a changed input, an upgrade or an edit of the code reads a different entry and the old one is
simply never read again. Entries are written to a temporary file and renamed into place, so a
reader sees a whole entry or none, and two reports building at the same time may both write the
same entry safely. The cache only saves time: an entry that cannot be read or written is
computed again, and the result is the same text either way.

An object entry is a pickle read back by an unpickler that builds only the classes its caller
names (and numpy arrays): a foreign or tampered file cannot make it import or call anything else,
and is computed again like a damaged one.

The folder is ``$PIDOB_CACHE_DIR`` when set (an empty value turns the cache off), else
``$XDG_CACHE_HOME/pidob_design`` or ``~/.cache/pidob_design``.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import pickle
import tempfile
import time
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from functools import partial
from importlib import metadata
from pathlib import Path
from typing import Any, TypeVar

import pidob_design
from pidob_design.version import VERSION

__all__ = [
    "CACHE_ENVIRONMENT",
    "cache_enabled",
    "cache_folder",
    "cache_key",
    "cached_object",
    "cached_text",
    "library_versions",
    "package_source",
    "read_batch",
    "read_object",
    "shared_entries",
    "source_text",
    "store_object",
]

Result = TypeVar("Result")

_ARRAY_GLOBALS = frozenset(
    {
        ("numpy", "dtype"),
        ("numpy", "ndarray"),
        ("numpy._core.multiarray", "scalar"),
        ("numpy._core.multiarray", "_reconstruct"),
        ("numpy._core.numeric", "_frombuffer"),
    }
)
"""What pickle needs to rebuild numpy arrays and scalars (numpy 2 module names)."""

MAX_OBJECT_ENTRIES = 64
"""Object entries kept per kind (a flight's is about 1 MB); the least recently used go first."""

CACHE_ENVIRONMENT = "PIDOB_CACHE_DIR"
"""Environment variable naming the cache folder; empty turns the cache off."""

CLAIM_PATIENCE = 120.0
"""Seconds an entry another process claimed is waited for before it is computed here too
(a claim whose process has ended is not waited for)."""
_CLAIM_POLL = 0.01
"""Seconds between two looks for an entry another process computes."""


def cache_folder(kind: str) -> Path | None:
    """The folder of the entries of ``kind`` (such as ``"equations"``), or None when off."""
    if not cache_enabled():
        return None
    chosen = os.environ.get(CACHE_ENVIRONMENT)
    if chosen is not None:
        return Path(chosen) / kind
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pidob_design" / kind


def cache_enabled() -> bool:
    """Whether the cache is on (``$PIDOB_CACHE_DIR`` is not set empty)."""
    return os.environ.get(CACHE_ENVIRONMENT) != ""


def cache_key(parts: Sequence[str]) -> str:
    """SHA-256 (hex) of ``parts`` and of the package version, unambiguous in the parts."""
    digest = hashlib.sha256()
    for part in (VERSION, *parts):
        encoded = part.encode("utf-8")
        digest.update(len(encoded).to_bytes(8, "little"))
        digest.update(encoded)
    return digest.hexdigest()


def _read(path: Path) -> bytes | None:
    try:
        return path.read_bytes()
    except OSError:
        return None


def _write(path: Path, data: bytes) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
    except OSError:
        pass  # a read-only or full disk only costs the time of computing again


def _decoded(data: bytes | None, valid: Callable[[str], bool]) -> str | None:
    if data is None:
        return None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return None
    return text if valid(text) else None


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
    text = _decoded(_read(path), valid)
    if text is None:
        text = compute()
        _write(path, text.encode("utf-8"))
    return text


def source_text(locations: Iterable[Path]) -> str:
    """The Python source of ``locations`` (files, and folders read whole), as one key part.

    A cache entry computed by code in these places names this text among its parts, so an
    edit of any of those modules reads a different entry. The files come in a fixed order,
    each after its name.
    """
    pieces = []
    for location in map(Path, locations):
        if location.is_dir():
            named = [
                (path.relative_to(location).as_posix(), path) for path in location.rglob("*.py")
            ]
        else:
            named = [(location.name, location)]
        for name, path in sorted(named):
            pieces.append(f"{name}\n{path.read_text(encoding='utf-8')}")
    return "\n".join(pieces)


def library_versions(names: Sequence[str]) -> tuple[str, ...]:
    """``"name version"`` of each installed distribution in ``names``, as key parts."""
    return tuple(f"{name} {metadata.version(name)}" for name in names)


def package_source(subpackages: Sequence[str]) -> str:
    """:func:`source_text` of the package's top-level modules and of ``subpackages`` (such as
    ``"design"``): the code a cache entry computed by those layers depends on."""
    package = Path(pidob_design.__file__).parent
    return source_text([*sorted(package.glob("*.py")), *(package / name for name in subpackages)])


Families = Mapping[str, Callable[[Any], bool]]
"""Package name → which of the globals of its modules an entry may name (classes of a kind)."""


class _NamedClassesUnpickler(pickle.Unpickler):
    """Builds the named classes, those its families admit, and numpy arrays; any other global
    is refused."""

    def __init__(
        self, data: bytes, allowed: frozenset[tuple[str, str]], families: Families
    ) -> None:
        super().__init__(io.BytesIO(data))
        self._allowed = allowed | _ARRAY_GLOBALS
        self._families = families

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in self._allowed:
            return super().find_class(module, name)
        for package, admits in self._families.items():
            if module == package or module.startswith(package + "."):
                found = super().find_class(module, name)
                if admits(found):
                    return found
        raise pickle.UnpicklingError(f"{module}.{name} is not a class of this entry")


def _unpickled(
    data: bytes | None,
    expected: type,
    allowed: frozenset[tuple[str, str]],
    families: Families,
) -> Any:
    if data is None:
        return None
    try:
        value = _NamedClassesUnpickler(data, allowed, families).load()
    except Exception:  # a truncated, foreign or tampered entry: compute again
        return None
    return value if type(value) is expected else None


def cached_object(
    kind: str,
    parts: Sequence[str],
    compute: Callable[[], Result],
    *,
    expected: type[Result],
    classes: Collection[type] = (),
) -> Result:
    """The object ``compute()`` returns for ``parts``, read from the cache when an entry exists.

    Parameters
    ----------
    kind : str
        Sub-folder of the cache (one per sort of entry).
    parts : sequence of str
        Everything the object depends on besides the package version (see :func:`cached_text`).
    compute : callable
        Produces the object when there is no entry; its exceptions propagate and nothing is
        stored.
    expected : type
        The type of the object; an entry holding anything else is computed again.
    classes : collection of type
        The other classes the object is built of (frozen dataclasses of its fields); with
        ``expected`` and numpy arrays, the only globals an entry may name.

    Notes
    -----
    A folder keeps :data:`MAX_OBJECT_ENTRIES` entries; writing one more deletes the least
    recently used (a read counts as a use).

    The computing is claimed, as in :func:`shared_entries`: a process that lacks an entry
    another is computing waits for it (at most :data:`CLAIM_PATIENCE`) and reads it.
    """

    read: list[Result] = []

    def kept() -> bool:
        value = read_object(kind, parts, expected=expected, classes=classes)
        if value is not None:
            read.append(value)
        return value is not None

    folder = cache_folder(kind)
    if folder is None:
        return compute()
    with contextlib.suppress(OSError):
        folder.mkdir(parents=True, exist_ok=True)
    claim = folder / f".{cache_key(parts)}.claim"
    claimed = None if kept() else _claim_or_wait(claim, kept, time.monotonic() + CLAIM_PATIENCE)
    if claimed is None:
        return read[-1]
    try:
        if claimed and kept():  # written just before the claim was taken
            return read[-1]
        value = compute()
        store_object(kind, parts, value)
        return value
    finally:
        if claimed:
            _release(claim)


def read_object(
    kind: str,
    parts: Sequence[str],
    *,
    expected: type[Result],
    classes: Collection[type] = (),
    families: Families | None = None,
) -> Result | None:
    """The object kept for ``parts`` (see :func:`cached_object`), or None if there is none.

    Parameters
    ----------
    kind, parts, expected, classes
        As for :func:`cached_object`.
    families : Mapping[str, callable], optional
        Further globals an entry may name, for objects built of more classes than can be
        listed (sympy expressions): package name → predicate on a global of one of its
        modules (``issubclass(found, sympy.Basic)``). Only those modules are imported to ask.

    Notes
    -----
    Reading an entry counts as a use of it.
    """
    folder = cache_folder(kind)
    if folder is None:
        return None
    allowed = frozenset((item.__module__, item.__qualname__) for item in (expected, *classes))
    path = folder / f"{cache_key(parts)}.pickle"
    value = _unpickled(_read(path), expected, allowed, families or {})
    if value is not None:
        _used(path)
    return value


def store_object(kind: str, parts: Sequence[str], value: object) -> None:
    """Keep ``value`` for ``parts`` (see :func:`cached_object`); nothing with the cache off.

    The folder is then pruned to its :data:`MAX_OBJECT_ENTRIES` most recently used entries.
    """
    folder = cache_folder(kind)
    if folder is None:
        return
    _write(
        folder / f"{cache_key(parts)}.pickle", pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    )
    _prune(folder, "*.pickle", MAX_OBJECT_ENTRIES)


def read_batch(
    kind: str, parts: Mapping[str, Sequence[str]], *, valid: Callable[[bytes], bool]
) -> tuple[dict[str, bytes], list[str]]:
    """The entries of ``parts`` the cache holds, and the names it lacks (in the order given).

    Parameters
    ----------
    kind : str
        Sub-folder of the cache (one per sort of entry).
    parts : Mapping[str, sequence of str]
        For each name, everything its bytes depend on besides the package version (see
        :func:`cached_text`).
    valid : callable
        Check of an entry read back (a truncated or foreign file counts as lacking).

    Returns
    -------
    found : dict
        Bytes by name; each entry read counts as a use (:func:`shared_entries` keeps the most
        recently used).
    missing : list of str
        The names without a valid entry; with the cache off, every name.
    """
    folder = cache_folder(kind)
    if folder is None:
        return {}, list(parts)
    found: dict[str, bytes] = {}
    for name, item in parts.items():
        path = folder / f"{cache_key(item)}.bin"
        data = _read(path)
        if data is not None and valid(data):
            found[name] = data
            _used(path)
    return found, [name for name in parts if name not in found]


def _claim(path: Path) -> bool:
    """Claim the computing of an entry (its claim file ``path``): False if a live process has.

    A claim is a file created exclusively, holding the claiming process's id. A claim whose
    process has ended, or older than :data:`CLAIM_PATIENCE`, is abandoned and taken over. On a
    disk where no claim can be made, every process computes (the cache only saves time).
    """
    for _ in range(2):
        try:
            handle = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            if not _abandoned(path):
                return False
            with contextlib.suppress(OSError):
                path.unlink()
            continue
        except OSError:
            return True
        with os.fdopen(handle, "w", encoding="ascii") as stream:
            stream.write(str(os.getpid()))
        return True
    return False


def _release(path: Path) -> None:
    """Release a claim this process holds."""
    with contextlib.suppress(OSError):
        path.unlink()


def _claim_or_wait(path: Path, kept: Callable[[], bool], deadline: float) -> bool | None:
    """Claim an entry, waiting while another live process holds its claim.

    Returns None once ``kept()`` finds the entry written, True once the claim ``path`` is this
    process's, and False when ``deadline`` (``time.monotonic``) has passed first: the entry is
    then computed here unclaimed, and the other process's claim is left alone.
    """
    while True:
        if _claim(path):
            return True
        if kept():
            return None
        if time.monotonic() > deadline:
            return False
        time.sleep(_CLAIM_POLL)


def _abandoned(path: Path) -> bool:
    """Whether the claim ``path`` names a process that has ended, or is too old to wait for."""
    try:
        text = path.read_text(encoding="ascii")
        age = time.time() - path.stat().st_mtime
    except (OSError, UnicodeDecodeError):
        return False  # gone since: the next look finds the entry, or claims it
    if age > CLAIM_PATIENCE:
        return True
    try:
        process = int(text)
    except ValueError:
        return False  # its process is writing its id
    try:
        os.kill(process, 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False  # alive, someone else's
    return False


def shared_entries(
    kind: str,
    parts: Mapping[str, Sequence[str]],
    compute: Callable[[list[str]], Mapping[str, bytes]],
    *,
    suffix: str,
    valid: Callable[[bytes], bool],
    chunk: int = 1,
    keep: int | None = None,
) -> dict[str, bytes]:
    """The entries of ``parts``: read where kept, the others computed once among the processes
    that need them at the same moment.

    The lacking names are taken in the order given, ``chunk`` at a time. Each is claimed
    before it is computed (a claim file beside its entry), and a name another process has
    claimed is left to it and read once written; so two reports that lack the same entries,
    walking them in the same order, each compute about half. A name whose claiming process
    ends without writing it (its computation failed) is computed here.

    Parameters
    ----------
    kind : str
        Sub-folder of the cache.
    parts : Mapping[str, sequence of str]
        For each name, everything its bytes depend on (see :func:`cached_text`).
    compute : callable
        Computes the bytes of a list of names; a name it leaves out has none (nothing is
        stored for it), and its exceptions propagate after the claims are released.
    suffix : str
        File suffix of the entries (``".txt"`` for those :func:`cached_text` reads).
    valid : callable
        Check of an entry read back.
    chunk : int
        Names computed by one call of ``compute``.
    keep : int, optional
        Prune the folder to its ``keep`` most recently used entries afterwards.

    Returns
    -------
    dict
        Bytes by name, for every name that has them; with the cache off, ``compute`` of all.
    """
    folder = cache_folder(kind)
    if folder is None:
        return dict(compute(list(parts)))
    with contextlib.suppress(OSError):
        folder.mkdir(parents=True, exist_ok=True)
    hashes = {name: cache_key(item) for name, item in parts.items()}
    found: dict[str, bytes] = {}

    def kept(name: str) -> bool:
        path = folder / f"{hashes[name]}{suffix}"
        data = _read(path)
        if data is None or not valid(data):
            return False
        found[name] = data
        _used(path)
        return True

    def claim(name: str) -> Path:
        return folder / f".{hashes[name]}.claim"

    def computed_here(names: list[str], *, claimed: bool = True) -> None:
        """Compute the ``names`` still lacking, then release their claims if they are ours."""
        try:
            lacking = [name for name in names if not kept(name)]  # written before the claim
            for name, data in (compute(lacking) if lacking else {}).items():
                _write(folder / f"{hashes[name]}{suffix}", data)
                found[name] = data
        finally:
            if claimed:
                for name in names:
                    _release(claim(name))

    lacking = [name for name in parts if not kept(name)]
    elsewhere: list[str] = []
    for start in range(0, len(lacking), max(1, chunk)):
        mine = []
        for name in lacking[start : start + max(1, chunk)]:
            (mine if _claim(claim(name)) else elsewhere).append(name)
        if mine:
            computed_here(mine)
    deadline = time.monotonic() + CLAIM_PATIENCE
    for name in elsewhere:  # in the order the other process computes them
        claimed = _claim_or_wait(claim(name), partial(kept, name), deadline)
        if claimed is not None:  # released without an entry (it failed), or waited too long
            computed_here([name], claimed=claimed)
    if keep is not None:
        _prune(folder, f"*{suffix}", keep)
    return found


def _used(path: Path) -> None:
    """Mark an entry read: :func:`_prune` keeps the most recently used."""
    with contextlib.suppress(OSError):
        os.utime(path)


def _prune(folder: Path, pattern: str, keep: int) -> None:
    """Delete all but the ``keep`` most recently used entries of ``folder``."""
    try:
        entries = sorted(folder.glob(pattern), key=lambda path: path.stat().st_mtime, reverse=True)
        for path in entries[keep:]:
            path.unlink(missing_ok=True)
    except OSError:
        pass  # another report pruned it first, or the folder is read-only
