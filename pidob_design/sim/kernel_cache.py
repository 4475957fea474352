"""numba's disk cache for the compiled kernel, stamped with all of the kernel's source files.

numba stamps a cached function with the file that defines it, but the machine code of
:func:`pidob_design.sim.kernel.run_points` holds the functions of
:mod:`~pidob_design.sim.kernel_model` and :mod:`~pidob_design.sim.kernel_layout` too (numba
compiles the callees into the caller and takes module constants as compile-time constants).
With the plain stamp an edit of ``kernel_model.py`` alone would leave a stale ``run_points`` in
the cache. Here every kernel function's stamp is one hash of all three files, so an edit of any
of them recompiles the kernel once; the cache keeps numba's places (``NUMBA_CACHE_DIR``, the
package's ``__pycache__``, the user's cache directory, in that order).
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from numba.core.caching import (
    CompileResultCacheImpl,
    FunctionCache,
    InTreeCacheLocator,
    UserProvidedCacheLocator,
    UserWideCacheLocator,
)

__all__ = ["KERNEL_SOURCES", "KernelFunctionCache", "cache_on_disk", "sources_stamp"]

_HERE = Path(__file__).resolve().parent

KERNEL_SOURCES: tuple[Path, ...] = tuple(
    _HERE / name for name in ("kernel.py", "kernel_model.py", "kernel_layout.py")
)
"""The files whose code the compiled kernel carries."""


def sources_stamp(paths: Sequence[Path] = KERNEL_SOURCES) -> str:
    """SHA-256 (hex) of the names and contents of ``paths``, in order.

    Raises
    ------
    OSError
        A file cannot be read.
    """
    digest = hashlib.sha256()
    for path in paths:
        content = Path(path).read_bytes()
        digest.update(f"{Path(path).name}\0{len(content)}\0".encode())
        digest.update(content)
    return digest.hexdigest()


@functools.cache
def _imported_stamp() -> str:
    """The stamp of the sources as this process imported them (numba stamps a function's
    cache when it is decorated, at import)."""
    return sources_stamp()


class _KernelSourcesStamp:
    """Locator mixin: the stamp of all kernel sources instead of the defining file's."""

    def get_source_stamp(self) -> Any:
        try:
            return _imported_stamp()
        except OSError:  # sources not on disk (a frozen build): numba's own stamp
            return super().get_source_stamp()  # type: ignore[misc]


class _UserProvidedLocator(_KernelSourcesStamp, UserProvidedCacheLocator):
    """``NUMBA_CACHE_DIR``, when set."""


class _InTreeLocator(_KernelSourcesStamp, InTreeCacheLocator):
    """The package's ``__pycache__``, when writable."""


class _UserWideLocator(_KernelSourcesStamp, UserWideCacheLocator):
    """The user's cache directory."""


class _KernelCacheImpl(CompileResultCacheImpl):
    """numba's compile-result cache, found by the locators above (first that applies)."""

    _locator_classes = (_UserProvidedLocator, _InTreeLocator, _UserWideLocator)


class KernelFunctionCache(FunctionCache):
    """numba's function cache with the kernel sources' stamp (:func:`sources_stamp`)."""

    _impl_class = _KernelCacheImpl


def cache_on_disk(dispatcher: Callable[..., Any]) -> Callable[..., Any]:
    """Give a numba dispatcher made without ``cache=True`` the kernel's disk cache.

    This is numba's ``Dispatcher.enable_caching`` with :class:`KernelFunctionCache` in place
    of its ``FunctionCache``. A plain function (``NUMBA_DISABLE_JIT=1``) is returned as is.

    Raises
    ------
    RuntimeError
        No cache directory is writable (numba's "no locator available").
    """
    function = getattr(dispatcher, "py_func", None)
    if function is None:
        return dispatcher
    dispatcher._cache = KernelFunctionCache(function)  # type: ignore[attr-defined]
    return dispatcher
