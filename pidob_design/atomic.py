"""Atomic output: a reader sees the old file or folder or the new one, never half of one, and
never nothing.

- Files are written to a hidden ``.NAME.writing-*`` file beside the target and renamed over it
  (``rename(2)`` replaces a file atomically).
- Folders are built under a hidden ``.NAME.building-*`` name and exchanged with the previous
  folder in one step by Linux's ``renameat2(RENAME_EXCHANGE)``, so the target path always
  names a complete folder. Where that call does not exist (other systems, or file systems
  without it) the fallback is two renames, previous folder aside then new folder in; a crash
  between them leaves the previous folder as ``.NAME.old-*``, which the next write to the same
  target puts back before anything else.
- Every temporary is locked (``fcntl.flock``) by its writer while it is in use, so a later
  write removes exactly the temporaries of writers that have died, and never those of a
  writer still at work.
- Swaps into one parent folder are serialised by a lock on that folder: concurrent writers of
  one target queue, and the last to finish wins with a complete folder. A writer that cannot
  get the lock within :data:`LOCK_TIMEOUT` seconds gives up with one line.

:func:`output_problem` says, before any work is done, why a path could not be written.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import functools
import os
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from pidob_design.errors import UsageError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "LOCK_TIMEOUT",
    "atomic_directory",
    "atomic_write_bytes",
    "atomic_write_text",
    "exchange_paths",
    "exclusive_folder",
    "output_problem",
    "publish_directory",
    "remove_stale_temporaries",
]

LOCK_TIMEOUT = 60.0
"""Seconds a writer waits for another writer's swap into the same folder before giving up."""

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_TEMPORARY_KINDS = ("building", "old", "writing")
_TEMPORARY_MARGIN = 20
"""Bytes a temporary's name adds to its target's: ``.NAME.building-`` and 8 random letters."""


@functools.cache
def _renameat2() -> Callable[..., int] | None:
    """``renameat2`` from the C library, or None where it does not exist."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        function = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    function.restype = ctypes.c_int
    return function


def exchange_paths(first: str | os.PathLike[str], second: str | os.PathLike[str]) -> bool:
    """Swap two existing paths in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``).

    Returns
    -------
    bool
        True when swapped; False when this system or file system cannot exchange (nothing
        was changed, the caller falls back to two renames).

    Raises
    ------
    OSError
        For any other failure (for example a missing path).
    """
    function = _renameat2()
    if function is None:
        return False
    if function(_AT_FDCWD, os.fsencode(first), _AT_FDCWD, os.fsencode(second), _RENAME_EXCHANGE):
        code = ctypes.get_errno()
        if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
            return False
        raise OSError(code, os.strerror(code), os.fspath(second))
    return True


@contextlib.contextmanager
def _held(path: Path, *, wait: float = 0.0) -> Iterator[bool]:
    """Hold an exclusive ``flock`` on ``path`` (a file or folder) for the ``with`` block.

    Yields True when the lock is held, False when ``wait`` seconds passed without it (or the
    path vanished). Without ``fcntl`` it always yields True and locks nothing.
    """
    if fcntl is None:  # pragma: no cover - not POSIX
        yield True
        return
    try:
        descriptor = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        yield False
        return
    try:
        deadline = time.monotonic() + wait
        while True:
            try:
                fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    yield False
                    return
                time.sleep(0.02)
        yield True
    finally:
        os.close(descriptor)


@contextlib.contextmanager
def _swap_lock(parent: Path) -> Iterator[None]:
    """Serialise swaps into ``parent``; refuse with one line after :data:`LOCK_TIMEOUT` s."""
    with _held(parent, wait=LOCK_TIMEOUT) as held:
        if not held:
            raise UsageError(
                f"{parent}: another pidob process has been writing here for "
                f"{LOCK_TIMEOUT:g} s; try again when it has finished"
            )
        yield


@contextlib.contextmanager
def exclusive_folder(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the folder ``path`` (created if missing) for one writer; refuse a second one.

    Raises
    ------
    UsageError
        If another live process holds it; the message names the folder.
    """
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    with _held(folder) as held:
        if not held:
            raise UsageError(f"{folder}: another pidob process is writing here; wait for it")
        yield folder


def _temporaries(target: Path) -> Iterator[tuple[str, Path]]:
    prefix = f".{target.name}."
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        kind = entry.name[len(prefix) :].split("-", 1)[0]
        if kind in _TEMPORARY_KINDS:
            yield kind, Path(entry.path)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def remove_stale_temporaries(path: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporaries of writers of ``path`` that died, and restore a lost folder.

    A ``.NAME.building-*`` folder, ``.NAME.writing-*`` file or ``.NAME.old-*`` folder whose
    lock is free belongs to no live writer. If ``path`` itself is missing and a previous
    folder was set aside (``.NAME.old-*``, only by the two-rename fallback), it is put back
    instead of removed.

    Returns
    -------
    list of Path
        The temporaries removed or restored.
    """
    target = Path(path)
    handled = []
    for kind, temporary in sorted(_temporaries(target), key=lambda item: item[0] != "old"):
        with _held(temporary) as free:
            if not free:
                continue
            if kind == "old" and not os.path.lexists(target):
                os.rename(temporary, target)
            else:
                _remove(temporary)
        handled.append(temporary)
    return handled


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, mode: int = 0o644) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and rename it.

    Parameters
    ----------
    path : path-like
        Destination; its parent folder is created if missing.
    data : bytes
        Full contents.
    mode : int
        Permission bits of the file; default ``0o644`` (readable by everyone, like any output
        of the toolbox; the temporary file alone would be readable by its owner only).

    Returns
    -------
    Path
        The destination path.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.writing-", dir=target.parent)
    try:
        with os.fdopen(handle, "wb") as stream:
            if fcntl is not None:
                fcntl.flock(stream.fileno(), fcntl.LOCK_EX)
            stream.write(data)
            os.fchmod(stream.fileno(), mode)
            stream.flush()
            os.fsync(stream.fileno())
            os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str, mode: int = 0o644) -> Path:
    """Write UTF-8 ``text`` atomically; see :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"), mode)


def publish_directory(staging: str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """Put the finished folder ``staging`` in place of ``path``; ``path`` is never absent.

    ``staging`` must be in the same folder as ``path``. The previous folder, if any, is
    exchanged with ``staging`` in one step and then removed (two renames where the system
    cannot exchange; see the module notes).

    Raises
    ------
    UsageError
        If ``path`` exists and is not a folder, or another writer holds the folder's lock
        for longer than :data:`LOCK_TIMEOUT` s.
    """
    built, target = Path(staging), Path(path)
    with _swap_lock(target.parent):
        remove_stale_temporaries(target)
        if not os.path.lexists(target):
            os.rename(built, target)
            return
        if not target.is_dir():
            raise UsageError(f"{target} exists and is not a folder")
        if exchange_paths(built, target):
            retired = built
        else:
            retired = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            os.rmdir(retired)
            os.rename(target, retired)
            os.rename(built, target)
    _remove(retired)


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Build a folder under a temporary name and swap it into place on success.

    The body of the ``with`` block writes into the yielded temporary folder. On normal exit
    the previous folder at ``path`` (if any) is exchanged for it by :func:`publish_directory`;
    on an exception or an interruption the temporary folder is removed and ``path`` is left
    untouched. Temporaries left by writers that died are removed first.

    Parameters
    ----------
    path : path-like
        Final location of the folder.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    try:  # one look: between another writer's two renames the folder is absent a moment
        existing = os.stat(target).st_mode
    except FileNotFoundError:
        existing = None  # absent; a dangling link is refused under the lock, when publishing
    if existing is not None and not stat.S_ISDIR(existing):
        raise UsageError(f"{target} exists and is not a folder")
    with contextlib.ExitStack() as stack:
        with _swap_lock(target.parent):
            remove_stale_temporaries(target)
            staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.building-", dir=target.parent))
            staging.chmod(0o755)  # mkdtemp makes it private; an output folder is meant to be read
            stack.enter_context(_held(staging))
        try:
            yield staging
            publish_directory(staging, target)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise


def _is_read_only(folder: Path) -> bool:
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def _writable(folder: Path) -> str | None:
    """Why new entries cannot be made in the existing folder ``folder``, or None."""
    if _is_read_only(folder):
        return f"{folder} is on a read-only file system"
    try:
        probe = tempfile.mkdtemp(prefix=".pidob-write-check-", dir=folder)
    except OSError as error:
        return f"cannot write in {folder}: {error.strerror or error}"
    os.rmdir(probe)
    return None


def _lstat(path: Path) -> os.stat_result | str | None:
    """``lstat`` of ``path``; None when absent; the reason as text when it cannot be asked."""
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as error:
        if error.errno == errno.ENOTDIR:
            return None
        return f"{path}: {error.strerror or error}"


def _existing_ancestor(path: Path) -> Path | str:
    """The nearest existing ancestor folder of ``path``, or why there is none."""
    for ancestor in path.absolute().parents:
        found = _lstat(ancestor)
        if isinstance(found, str):
            return found
        if found is None:
            continue
        try:
            mode = os.stat(ancestor).st_mode
        except OSError as error:
            return f"{ancestor}: {error.strerror or error}"
        if not stat.S_ISDIR(mode):
            return f"{ancestor} is a file, not a folder"
        return ancestor
    return "no existing folder above it"  # pragma: no cover - the root always exists


def output_problem(path: str | os.PathLike[str], *, folder: bool) -> str | None:
    """Why ``path`` could not be written as a folder (or as a file), or None if it could.

    Checked without writing anything that stays: the path or its nearest existing ancestor
    must be a folder in which entries can be made (probed by making and removing one), the
    path must not be a file where a folder goes (nor the reverse), not a dangling symbolic
    link or a link loop, and every name must fit the file system.

    Parameters
    ----------
    path : path-like
        The output file or folder.
    folder : bool
        True for an output folder, False for an output file.

    Returns
    -------
    str or None
        One line naming the path and what is wrong with it.
    """
    target = Path(path)
    if not str(path):
        return "empty path"
    found = _lstat(target)
    if isinstance(found, str):
        return found
    if found is not None:
        if stat.S_ISLNK(found.st_mode):
            try:
                mode = os.stat(target).st_mode
            except OSError as error:
                if error.errno == errno.ENOENT:
                    return f"{target} is a dangling symbolic link to {os.readlink(target)}"
                return f"{target}: {error.strerror or error}"
        else:
            mode = found.st_mode
        if folder and not stat.S_ISDIR(mode):
            return f"{target} exists and is not a folder"
        if not folder and stat.S_ISDIR(mode):
            return f"{target} is a folder; give a file name"
    ancestor = _existing_ancestor(target)
    if isinstance(ancestor, str):
        return ancestor
    try:
        limit = os.pathconf(ancestor, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    longest = limit - _TEMPORARY_MARGIN
    for part in target.parts:
        if len(os.fsencode(part)) > longest:
            return f"{target}: a name longer than {longest} bytes (the file system allows {limit})"
    return _writable(ancestor)
