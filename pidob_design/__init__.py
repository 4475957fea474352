"""pidob_design: design, verify and defend a PI disturbance observer + backstepping
attitude controller for quadrotors.

Examples
--------
>>> import pidob_design
>>> design = pidob_design.load_design("paper")
>>> design.observer.k1, design.observer.k2
((10.0, 10.0, 10.0), (100.0, 100.0, 100.0))
"""

import importlib
from importlib.metadata import PackageNotFoundError, version

from pidob_design.design import Design, load_design

try:
    __version__ = version("pidob-design")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+source"

__all__ = ["Design", "__version__", "explore", "load_design"]

_LAZY = {"explore": "pidob_design.explorer"}


def __getattr__(name: str):
    """Import heavy entry points (``explore``) on first use; ``import pidob_design`` stays light."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'pidob_design' has no attribute {name!r}")
