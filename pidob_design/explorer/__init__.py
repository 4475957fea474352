"""The offline k1/k2 explorer: one self-contained HTML page per design.

:func:`build_explorer_page` renders it, :func:`explore` shows it inline in Jupyter, and
``pidob explore`` writes it to a file. See ``vendor/README.md`` for the embedded chart library.
"""

from pidob_design.explorer.page import UPLOT_VERSION, ExplorerPage, build_explorer_page, explore
from pidob_design.explorer.payload import explorer_payload

__all__ = ["UPLOT_VERSION", "ExplorerPage", "build_explorer_page", "explore", "explorer_payload"]
