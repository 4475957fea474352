"""Page-by-page checks of a built report, shared by the report tests.

A page reads well when no table is empty, no ink crosses the right margin of the A4 page box
(text or a table wider than the text block would), and the decision summary stands alone on
page 1 with the contents on page 2.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pypdf
from PIL import Image

MARGIN_RIGHT_MM = 17.0
"""Right page margin of the stylesheet's ``@page`` rule."""
BODY_TOP_MM, BODY_BOTTOM_MM = 19.0, 20.0
"""Top and bottom page margins (the running header and footer sit inside them)."""


def right_margin_ink(page: np.ndarray, dpi: int) -> int:
    """Dark pixels in the right margin of a rasterised A4 page, between header and footer.

    Parameters
    ----------
    page : ndarray
        Grey levels (0 black … 255 white), shape (height, width).
    dpi : int
        Resolution of the rasterisation.
    """
    per_mm = dpi / 25.4
    height, width = page.shape
    left = int(np.ceil(width - (MARGIN_RIGHT_MM - 1.0) * per_mm))  # 1 mm of tolerance
    top, bottom = int(BODY_TOP_MM * per_mm), int(height - BODY_BOTTOM_MM * per_mm)
    return int(np.count_nonzero(page[top:bottom, left:] < 200))


def check_pages_read_well(folder: Path, slug: str, scratch: Path, dpi: int = 40) -> None:
    """Assert that the report in ``folder`` reads well page by page (see the module notes)."""
    html = (folder / "index.html").read_text(encoding="utf-8")
    bodies = re.findall(r"<tbody>(.*?)</tbody>", html, flags=re.S)
    assert bodies, "the report has tables"
    assert all("<tr>" in body for body in bodies), "a table has no rows"
    pdf = folder / f"{slug}.pdf"
    reader = pypdf.PdfReader(pdf)
    first = " ".join(reader.pages[0].extract_text().split())
    assert "Decision summary" in first and "What would change the verdict" in first
    assert "contents" in reader.pages[1].extract_text().lower()
    subprocess.run(
        ["pdftoppm", "-r", str(dpi), "-gray", "-png", str(pdf), str(scratch / "page")],
        check=True,
        capture_output=True,
        timeout=300,
    )
    pages = sorted(scratch.glob("page-*.png"))
    assert len(pages) == len(reader.pages)
    for path in pages:
        grey = np.asarray(Image.open(path).convert("L"))
        assert right_margin_ink(grey, dpi) == 0, f"{path.name}: ink in the right margin"
