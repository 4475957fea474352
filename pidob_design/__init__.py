"""pidob_design: design, verify and defend a PI disturbance observer + backstepping
attitude controller for quadrotors.

Examples
--------
>>> import pidob_design
>>> design = pidob_design.load_design("paper")
>>> design.observer.k1, design.observer.k2
((10.0, 10.0, 10.0), (100.0, 100.0, 100.0))
"""

from importlib.metadata import PackageNotFoundError, version

from pidob_design.design import Design, load_design

try:
    __version__ = version("pidob-design")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+source"

__all__ = ["Design", "__version__", "load_design"]
