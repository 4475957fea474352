"""Deferred imports, so that a command loads only the libraries it uses.

Two tools, both used at the top of a module (the edge of a layer), never inside functions:

- :func:`lazy_import` binds a heavy third-party module (python-control, scipy.signal,
  scipy.optimize) whose code runs on the first attribute access;
- :func:`lazy_exports` gives a package ``__getattr__``/``__dir__`` that import a public name's
  module on first use, as in ``control/__init__.py`` but without the start-up cost.

Examples
--------
>>> colorsys = lazy_import("colorsys")
>>> colorsys.rgb_to_hsv(1.0, 0.0, 0.0)
(0.0, 1.0, 1.0)
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable, Mapping
from types import ModuleType
from typing import Any

__all__ = ["is_loaded", "lazy_exports", "lazy_import"]


def lazy_import(name: str) -> ModuleType:
    """Return module ``name``, executed on its first attribute access.

    Parameters
    ----------
    name : str
        Absolute module name, e.g. ``"control"`` or ``"scipy.signal"``.

    Returns
    -------
    module
        The module itself if it is already imported, else a lazily executed module registered
        in ``sys.modules`` (so later ``import name`` statements share it).
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    parent, _, child = name.rpartition(".")
    if parent:
        setattr(sys.modules[parent], child, module)
    return module


def is_loaded(name: str) -> bool:
    """Whether module ``name`` has been executed (not merely bound by :func:`lazy_import`)."""
    module = sys.modules.get(name)
    return module is not None and not isinstance(module, importlib.util._LazyModule)


def lazy_exports(
    package: str, exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """Module ``__getattr__`` and ``__dir__`` that import each exported name on first use.

    Parameters
    ----------
    package : str
        ``__name__`` of the package that exports the names.
    exports : mapping of str to str
        Public name → ``"module:attribute"`` or ``"module"`` (absolute module names). Without
        an attribute the attribute has the public name, unless the module is the package's
        submodule of that name, which is then the value itself.

    Returns
    -------
    getattr, dir : callable
        To assign to the package's ``__getattr__`` and ``__dir__``. A loaded name is cached in
        the package's namespace, so ``__getattr__`` runs once per name.
    """
    namespace = sys.modules[package].__dict__

    def module_getattr(name: str) -> Any:
        target = exports.get(name)
        if target is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module_name, _, attribute = target.partition(":")
        module = importlib.import_module(module_name)
        if not attribute and module_name == f"{package}.{name}":
            value: Any = module
        else:
            value = getattr(module, attribute or name)
        namespace[name] = value
        return value

    def module_dir() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return module_getattr, module_dir
