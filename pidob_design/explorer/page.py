"""Build the self-contained explorer page: one HTML file with its scripts, styles and data.

The page needs no server and no network: uPlot (vendored under ``vendor/``), the page's own
JavaScript and CSS and the design's data are all inlined. User text (the design's name,
description and origin) is escaped by Jinja2's autoescape; the embedded JSON is escaped for a
``<script>`` element.
"""

from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import jinja2
from markupsafe import Markup

from pidob_design import __version__
from pidob_design.atomic import atomic_write_text
from pidob_design.design import Design, load_design
from pidob_design.design.schema import AXES
from pidob_design.explorer.cockpit_payload import (
    COCKPIT_SCRIPTS,
    cockpit_context,
    cockpit_payload,
)
from pidob_design.explorer.payload import ENGINE_NAME, explorer_payload, map_ranges
from pidob_design.explorer.readouts import OBSERVER_READOUTS, readout_rows

__all__ = ["UPLOT_VERSION", "ExplorerPage", "build_explorer_page", "explore"]

UPLOT_VERSION: str = "1.6.32"
"""Version of the vendored uPlot (``vendor/README.md`` records its source and licence)."""

_PACKAGE = "pidob_design.explorer"

_LAWS: tuple[tuple[str, str], ...] = (
    ("linear", "linear  (paper eq. 5)"),
    ("high-gain", "high-gain"),
    ("bandwidth", "bandwidth  (ζ = 1)"),
)


def _read(relative: str) -> str:
    return resources.files(_PACKAGE).joinpath(relative).read_text(encoding="utf-8")


def _inline_script(text: str, name: str) -> Markup:
    """Mark a script safe for inlining after checking it cannot close its element."""
    if "</script" in text.lower() or "<!--" in text:
        raise ValueError(f"{name} contains '</script' or '<!--' and cannot be inlined")
    return Markup(text)


def _script_json(value: Any) -> Markup:
    """JSON for a ``<script type="application/json">`` element: no ``<``, ``>`` or ``&``."""
    text = json.dumps(value, ensure_ascii=False, allow_nan=False, separators=(",", ":"))
    for character, escape in (
        ("<", "\\u003c"),
        (">", "\\u003e"),
        ("&", "\\u0026"),
        ("\u2028", "\\u2028"),
        ("\u2029", "\\u2029"),
    ):
        text = text.replace(character, escape)
    return Markup(text)


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader(_PACKAGE, "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )


_RATE_SOURCES = {
    "given": "given in disturbance.rate_bound",
    "model": "bounded from the disturbance model over the design's state envelope",
    "estimate": "an estimate, sampled from the disturbance expressions over the state envelope",
    "unit": "no a-priori bound (per unit bζ until one is entered)",
}


def _notes(payload: dict[str, Any]) -> tuple[str, str]:
    sources = payload["b_zeta"]["source"]
    if len(set(sources)) == 1:
        b_zeta = f"bζ bounds |ḋ| (paper assumption 1): {_RATE_SOURCES[sources[0]]}."
    else:
        parts = "; ".join(
            f"{axis}: {_RATE_SOURCES[source]}" for axis, source in zip(AXES, sources, strict=True)
        )
        b_zeta = f"bζ bounds |ḋ| (paper assumption 1). {parts}."
    if payload["ts"]["source"] == "sample_rate":
        ts = "Tₛ = 1/simulation.sample_rate of the design."
    else:
        ts = (
            "The design runs the observer in continuous time; Tₛ starts at the integration "
            "step (simulation.step, or the step chosen by simulation.tolerance)."
        )
    return b_zeta, ts


@dataclass(frozen=True)
class ExplorerPage:
    """A rendered explorer page.

    Attributes
    ----------
    design_name : str
        Name of the design the page starts from.
    html : str
        The complete, self-contained HTML document.
    """

    design_name: str
    html: str

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write the page atomically to ``path`` (mode 0644: a page to share) and return it."""
        return atomic_write_text(path, self.html, mode=0o644)

    def _repr_html_(self) -> str:
        """The page inline in a notebook: an iframe whose ``srcdoc`` is the escaped document."""
        title = html.escape(f"k1/k2 explorer: {self.design_name}", quote=True)
        document = html.escape(self.html, quote=True)
        return (
            f'<iframe title="{title}" srcdoc="{document}" sandbox="allow-scripts" '
            'allow="clipboard-write" '
            'style="width: 100%; height: 1500px; border: 1px solid #e2e8f0; border-radius: 6px;">'
            "</iframe>"
        )


def build_explorer_page(design: Design) -> ExplorerPage:
    """Render the explorer page of ``design``.

    Parameters
    ----------
    design : Design
        A loaded design (:func:`pidob_design.load_design`).

    Returns
    -------
    ExplorerPage

    Examples
    --------
    >>> from pidob_design import load_design
    >>> page = build_explorer_page(load_design("paper"))
    >>> page.html.startswith("<!DOCTYPE html>")
    True
    """
    payload = explorer_payload(design)
    payload["cockpit"] = cockpit_payload(design)
    (k1_low, k1_high), (k2_low, k2_high) = map_ranges(design)
    gains = [
        {
            "key": "k1",
            "label": "k1⁰",
            "unit": "1/s",
            "log_min": k1_low - 0.5,
            "log_max": k1_high + 0.5,
        },
        {
            "key": "k2",
            "label": "k2⁰",
            "unit": "1/s²",
            "log_min": k2_low - 1.0,
            "log_max": k2_high + 1.0,
        },
    ]
    b_zeta_note, ts_note = _notes(payload)
    template = _environment().get_template("explorer.html.j2")
    document = template.render(
        version=__version__,
        design_name=design.name,
        description=design.description,
        origin=payload["design"]["origin"],
        axes=list(AXES),
        gains=gains,
        laws=[{"key": key, "label": label} for key, label in _LAWS],
        linked=payload["linked"],
        readouts=readout_rows(OBSERVER_READOUTS),
        requirements=[
            {
                "key": item["key"],
                "label": item["label"],
                "limit_text": item["limit_text"],
                "color": item["color"],
            }
            for item in payload["requirements"]
        ],
        b_zeta_note=b_zeta_note,
        ts_note=ts_note,
        engine_name=ENGINE_NAME,
        uplot_version=UPLOT_VERSION,
        uplot_css=Markup(_read("vendor/uPlot.min.css")),
        page_css=Markup(_read("static/explorer.css")),
        payload_json=_script_json(payload),
        uplot_js=_inline_script(_read("vendor/uPlot.iife.min.js"), "uPlot.iife.min.js"),
        math_js=_inline_script(_read("static/explorer_math.js"), "explorer_math.js"),
        chart_kit_js=_inline_script(_read("static/explorer_chart_kit.js"), "explorer_chart_kit.js"),
        map_js=_inline_script(_read("static/explorer_map.js"), "explorer_map.js"),
        charts_js=_inline_script(_read("static/explorer_charts.js"), "explorer_charts.js"),
        app_js=_inline_script(_read("static/explorer_app.js"), "explorer_app.js"),
        cockpit_css=Markup(_read("static/explorer_cockpit.css")),
        cockpit_scripts=[_inline_script(_read(f"static/{name}"), name) for name in COCKPIT_SCRIPTS],
        **cockpit_context(design, payload["cockpit"]),
    )
    return ExplorerPage(design_name=design.name, html=document)


def explore(
    design: Design | str | os.PathLike[str], overrides: tuple[str, ...] = ()
) -> ExplorerPage:
    """The explorer page of a design, for Jupyter: the returned page displays itself inline.

    Parameters
    ----------
    design : Design, str or path-like
        A loaded design, a preset name or a design file.
    overrides : tuple of str
        ``--set`` style overrides (``"observer.k1=20"``) when ``design`` is a name or path.

    Returns
    -------
    ExplorerPage
        Shown in a notebook through ``_repr_html_``; ``.write(path)`` saves it.
    """
    if not isinstance(design, Design):
        design = load_design(design, tuple(overrides))
    return build_explorer_page(design)
