"""HTML to A4 PDF through WeasyPrint.

The page box, running header and footer, "Page N of M" and the table of contents' page
numbers (``target-counter``) are all in the stylesheet's print rules; this module only drives
WeasyPrint on the already rendered, self-contained HTML (no network access is possible: every
resource is inline, and the URL fetcher accepts ``data:`` URIs only and fails on anything
else).
"""

from __future__ import annotations

import logging

import weasyprint

__all__ = ["html_to_pdf"]


def html_to_pdf(html: str, title: str) -> bytes:
    """Render ``html`` (a complete page) to PDF bytes.

    Parameters
    ----------
    html : str
        Self-contained page from :func:`pidob_design.report.render.render_html`.
    title : str
        PDF document title (metadata).

    Returns
    -------
    bytes
        The PDF.
    """
    logging.getLogger("weasyprint").setLevel(logging.ERROR)
    logging.getLogger("fontTools").setLevel(logging.ERROR)
    fetcher = weasyprint.URLFetcher(allowed_protocols=("data",), fail_on_errors=True)
    document = weasyprint.HTML(string=html, url_fetcher=fetcher).render()
    document.metadata.title = title
    document.metadata.generator = "pidob_design"
    return document.write_pdf()
