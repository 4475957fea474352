"""The installed version of pidob_design, read from the package metadata on first use.

Importing :mod:`importlib.metadata` costs about 40 ms, a tenth of a command's start-up, so
``import pidob_design`` and the command line defer it until a version is printed or recorded.
"""

from importlib.metadata import PackageNotFoundError, version

__all__ = ["VERSION"]

try:
    VERSION: str = version("pidob-design")
except PackageNotFoundError:  # running from a source tree that is not installed
    VERSION = "0.0.0+source"
