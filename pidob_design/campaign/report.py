"""The campaign report: HTML and PDF in the style of the design report.

Built from the report layer's pieces (:mod:`pidob_design.report`: blocks, numbered figures and
tables, the page template, the figure style and WeasyPrint), with these sections:

1. **Summary**: the grid, the random factors, the headline, the metrics and their limits, the
   cells' integration step (:mod:`~pidob_design.campaign.report_steps`).
2. **Grid**: pass-rate and worst-case heatmaps over the grid (one panel per value of a third
   axis).
3. **Best cells**: ranked by pass rate, then by the primary metric's worst case.
4. **Replay**: the ``pidob simulate`` command of the worst sample of each best cell and of the
   grid.
5. **Provenance**: the campaign file, fingerprint, seeding scheme, store format and versions.

Every number in the text and tables is read from the JSON form of the result
(:meth:`CampaignResult.to_dict`) and formatted with
:func:`pidob_design.display.format_number`; the figures are drawn from the arrays.
The folder is written atomically (built under a temporary name, then renamed).
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from markupsafe import Markup
from numpy.typing import NDArray

from pidob_design.campaign.aggregate import CampaignResult
from pidob_design.campaign.report_steps import step_blocks, step_cell, step_text, steps_vary
from pidob_design.campaign.spec import format_toml_value
from pidob_design.campaign.store import STORE_FORMAT
from pidob_design.display import format_number
from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Cell,
    Paragraph,
    Preformatted,
    SectionContext,
    Subsection,
)
from pidob_design.report.builder import write_folder
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import TEXT_WIDTH, Figure, finish, new_figure, report_style
from pidob_design.report.pdf import html_to_pdf
from pidob_design.report.provenance import git_commit, package_versions
from pidob_design.report.render import Document, render_html

__all__ = ["campaign_figures", "render_campaign_html", "write_campaign_report"]

_VERSIONS = ("pidob-design", "numpy", "dask", "distributed", "pyarrow")
_RUNNING_HEADER = '@page { @top-right { content: "Campaign report"; } }\n'
_ANNOTATE_LIMIT = 14
"""Cells per grid side up to which each heatmap cell carries its value."""


def _rate(fraction: float | None) -> str:
    """A pass rate as an unsigned percentage: 0.27 → "27 %"."""
    if fraction is None:
        return "—"
    return f"{format_number(100.0 * fraction, 3)}\u00a0%"


def _axis_value_text(value: Any) -> str:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return format_number(value, 4)
    if isinstance(value, str):
        return value
    if isinstance(value, list) and all(isinstance(item, int | float) for item in value):
        return "[" + ", ".join(format_number(item, 4) for item in value) + "]"
    return format_toml_value(value)


def _panels(result: CampaignResult) -> list[tuple[str, NDArray[np.int64]]]:
    """Cell indices per heatmap panel, shaped (x values, y values)."""
    shape = result.spec.shape
    indices = np.arange(result.pass_rate.size).reshape(shape)
    if len(shape) == 1:
        return [("", indices[:, None])]
    if len(shape) == 2:
        return [("", indices)]
    third = result.spec.axes[2]
    return [
        (f"{third.title} = {_axis_value_text(value)}", indices[:, :, position])
        for position, value in enumerate(third.values)
    ]


def _heatmap(
    result: CampaignResult,
    values: NDArray[np.float64],
    *,
    key: str,
    caption: str,
    label: str,
    colours: str,
    percent: bool = False,
) -> Figure:
    """Draw ``values`` (one per cell) as heatmaps over the first two grid axes."""
    panels = _panels(result)
    axes_spec = result.spec.axes
    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    nx = len(axes_spec[0].values)
    ny = len(axes_spec[1].values) if len(axes_spec) > 1 else 1
    height = max(1.6, min(3.9, 0.34 * ny + 1.1)) * rows
    figure, axes = new_figure(rows, columns, height=height, width=TEXT_WIDTH)
    finite = values[np.isfinite(values)]
    norm = None
    low = high = None
    if percent:
        low, high = 0.0, 100.0
    elif finite.size:
        low, high = float(finite.min()), float(finite.max())
        if low > 0 and high / low > 20:
            norm = "log"
        if low == high:
            low, high = (low * 0.9, high * 1.1) if low else (-1.0, 1.0)
    shown = values * 100.0 if percent else values
    image = None
    for axis, (title, cells) in zip(axes.flat, panels, strict=False):
        grid = np.ma.masked_invalid(shown[cells].T)
        axis.set_facecolor("#c9ccd1")
        axis.grid(False)
        image = axis.imshow(
            grid, origin="lower", cmap=colours, norm=norm, vmin=low, vmax=high, aspect="auto"
        )
        axis.set_xticks(range(nx), [_axis_value_text(v) for v in axes_spec[0].values])
        axis.tick_params(axis="x", labelrotation=45 if nx > 6 else 0)
        axis.set_xlabel(axes_spec[0].title)
        if len(axes_spec) > 1:
            axis.set_yticks(range(ny), [_axis_value_text(v) for v in axes_spec[1].values])
            axis.set_ylabel(axes_spec[1].title)
        else:
            axis.set_yticks([])
        if title:
            axis.set_title(textwrap.fill(title, 40 // columns + 12), fontsize=7.5)
        if nx <= _ANNOTATE_LIMIT and ny <= _ANNOTATE_LIMIT:
            _annotate(axis, shown[cells], image, percent, 3 if nx * columns <= 10 else 2)
    for axis in list(axes.flat)[len(panels) :]:
        axis.set_visible(False)
    colourbar = figure.colorbar(image, ax=list(axes.flat)[: len(panels)], shrink=0.9)
    colourbar.set_label(textwrap.fill(label, 26), fontsize=7)
    colourbar.ax.tick_params(labelsize=7)
    colourbar.ax.yaxis.set_major_formatter(lambda value, _: format_number(value, 3))
    colourbar.ax.yaxis.set_minor_formatter(lambda value, _: "")
    alt = f"Heatmap of {label} over {' × '.join(a.title for a in axes_spec[:2])}"
    return finish(figure, key, caption, alt)


def _annotate(axis: Any, grid: NDArray[np.float64], image: Any, percent: bool, digits: int) -> None:
    for ix in range(grid.shape[0]):
        for iy in range(grid.shape[1]):
            value = grid[ix, iy]
            if not np.isfinite(value):
                text, dark = "∞", True
            else:
                text = f"{value:.0f}" if percent else format_number(value, digits)
                red, green, blue, _ = image.cmap(image.norm(value))
                dark = 0.2126 * red + 0.7152 * green + 0.0722 * blue > 0.5
            axis.text(
                ix,
                iy,
                text,
                ha="center",
                va="center",
                fontsize=5.2 if len(text) > 4 else 6,
                color="#111111" if dark else "#ffffff",
            )


def campaign_figures(result: CampaignResult) -> dict[str, Figure]:
    """Draw the pass-rate heatmap and one worst-case heatmap per metric, keyed by file stem."""
    samples = result.spec.random.samples
    figures = {}
    with report_style():
        figures["pass-rate"] = _heatmap(
            result,
            result.pass_rate,
            key="pass-rate",
            caption=(
                f"Pass rate per grid cell: the percentage of its {samples} Monte Carlo samples "
                "that meet every limit without diverging."
            ),
            label="pass rate (%)",
            colours="viridis",
            percent=True,
        )
        for number, summary in enumerate(result.metrics):
            metric = summary.metric
            worst = "largest" if metric.lower_is_better else "smallest"
            figures[f"worst-{number}"] = _heatmap(
                result,
                summary.worst,
                key=f"worst-{number}",
                caption=(
                    f"Worst case of {metric.title} per grid cell ({worst} value over its "
                    f"{samples} samples; grey, ∞: a sample diverged or never settled)."
                ),
                label=f"worst {metric.title}",
                colours="magma_r" if metric.lower_is_better else "magma",
            )
    return figures


def _cell_text(cell: dict[str, Any]) -> str:
    return ", ".join(f"{key} = {_axis_value_text(value)}" for key, value in cell["values"].items())


def _limit_text(metric: dict[str, Any], campaign_metric: dict[str, Any], limit: Any) -> str:
    if limit is None:
        return "collected only"
    sign = "≤" if metric["lower_is_better"] else "≥"
    source = campaign_metric["requirement"]
    text = f"{sign} {format_number(limit)}"
    return f"{text} ({source})" if source else text


def _summary(data: dict[str, Any], context: RenderContext) -> SectionContext:
    campaign = data["campaign"]
    cells = data["cells"]
    samples = data["samples_per_cell"]
    axes = " × ".join(f"{axis['label']} ({len(axis['values'])})" for axis in campaign["axes"])
    random = campaign["random"]
    epsilon = random["epsilon"]
    factors = [
        "ε interval "
        + ("of the design (mismatch.interval)" if epsilon is None else _pair(epsilon)),
        f"noise seeds from numpy.random.SeedSequence({random['seed']}), "
        f"{random['streams']} streams",
    ]
    if random["disturbance_scale"] is not None:
        factors.append(f"disturbance scale {_pair(random['disturbance_scale'])}")
    if random["disturbance_bias"] is not None:
        factors.append(f"disturbance bias {_pair(random['disturbance_bias'])} rad/s²")
    overview = Paragraph(
        Markup(
            "Grid {axes}: {cells} cells × {samples} samples = {runs} closed-loop runs of the "
            "<code>{design}</code> design with the {controller} controller. Random factors: "
            "{factors}."
        ).format(
            axes=axes,
            cells=len(cells),
            samples=samples,
            runs=len(cells) * samples,
            design=campaign["design"],
            controller=campaign["controller"],
            factors="; ".join(factors),
        )
    )
    rows = []
    for metric, spec_metric in zip(data["metrics"], campaign["metrics"], strict=True):
        limits = {item["limit"] for item in metric["cells"]}
        limit = next(iter(limits)) if len(limits) == 1 else None
        rates = [item["pass_rate"] for item in metric["cells"] if item["pass_rate"] is not None]
        worst = [item["worst"] for item in metric["cells"]]
        finite = [value for value in worst if value is not None]
        best_worst = (min if metric["lower_is_better"] else max)(finite) if finite else None
        rows.append(
            (
                metric["label"],
                _limit_text(metric, spec_metric, limit) if len(limits) == 1 else "varies by cell",
                Cell(format_number(sum(r == 1.0 for r in rates)) if rates else "—", True),
                Cell(_rate(max(rates)) if rates else "—", True),
                Cell(format_number(best_worst), True),
            )
        )
    table = context.table(
        "Metrics collected and the limits they are judged against.",
        ("Metric", "Limit", "Cells at 100 %", "Best pass rate", "Best worst case"),
        rows,
        notes="A sample passes when it meets every limit and does not diverge.",
    )
    best = data["best_cells"][0]
    best_cell = cells[best]
    rates = [item["pass_rate"] for item in cells]
    headline = Callout(
        Markup(
            "Best cell: {values}, pass rate {rate} ({diverged} diverged). Over the grid the "
            "pass rate ranges from {low} to {high}; {full} of {count} cells pass every sample."
        ).format(
            values=_cell_text(best_cell),
            rate=_rate(best_cell["pass_rate"]),
            diverged=best_cell["diverged"],
            low=_rate(min(rates)),
            high=_rate(max(rates)),
            full=sum(rate == 1.0 for rate in rates),
            count=len(rates),
        ),
        tone="finding",
        title="Headline",
    )
    steps = step_blocks(data, context)
    statistics = data["statistics"]
    run = context.table(
        "This run (wall time and throughput vary between runs and machines).",
        ("Executor", "Workers", "Chunks run", "Chunks reused", "Wall time (s)", "Throughput"),
        [
            (
                statistics["executor"],
                Cell(format_number(statistics["workers"]), True),
                Cell(format_number(statistics["chunks_run"]), True),
                Cell(format_number(statistics["chunks_reused"]), True),
                Cell(format_number(statistics["wall_time"], 3), True),
                Cell(format_number(statistics["throughput"], 3), True),
            )
        ],
        notes="Throughput: closed-loop seconds simulated per wall-clock second.",
        compact=True,
    )
    return SectionContext(
        key="summary",
        title="Summary",
        lead=campaign["description"] or "A Monte Carlo campaign over a grid of designs.",
        blocks=(overview, headline, table, *steps, run),
    )


def _pair(values: Sequence[float]) -> str:
    return f"U({format_number(values[0])}, {format_number(values[1])})"


def _grid(data: dict[str, Any], context: RenderContext) -> SectionContext:
    blocks = [
        Paragraph(
            "Each square is one grid cell. The worst case is the largest value over the cell's "
            "samples (over the three axes where the metric is per axis)."
        ),
        context.figure("pass-rate"),
    ]
    for number in range(len(data["metrics"])):
        blocks.append(context.figure(f"worst-{number}"))
    return SectionContext(
        key="grid",
        title="Pass rate and worst case over the grid",
        lead="Where the design space is robust to the random factors, and where it is not.",
        blocks=tuple(blocks),
    )


def _best(data: dict[str, Any], context: RenderContext) -> SectionContext:
    cells = data["cells"]
    axes = data["campaign"]["axes"]
    header = ["Rank", "Cell", *(axis["label"] for axis in axes), "Pass rate", "Diverged"]
    varying = steps_vary(cells)
    if varying:
        header.append("Step (s)")
    for number, _ in enumerate(data["metrics"], start=1):
        header += [f"M{number} median", f"M{number} worst"]
    rows = []
    for rank, index in enumerate(data["best_cells"], start=1):
        cell = cells[index]
        row = [
            Cell(str(rank), True),
            Cell(str(index), True),
            *(Cell(_axis_value_text(cell["values"][axis["key"]]), True) for axis in axes),
            Cell(_rate(cell["pass_rate"]), True),
            Cell(str(cell["diverged"]), True),
        ]
        if varying:
            row.append(step_cell(cell["step"]))
        for metric in data["metrics"]:
            summary = metric["cells"][index]
            row += [
                Cell(format_number(summary["percentiles"].get("p50")), True),
                Cell(format_number(summary["worst"]), True),
            ]
        rows.append(row)
    legend = "; ".join(
        f"M{number}: {metric['label']}" for number, metric in enumerate(data["metrics"], start=1)
    )
    table = context.table(
        "The best cells: highest pass rate, then smallest worst case of the primary metric (M1).",
        header,
        rows,
        notes=legend + ". Median: 50th percentile over the cell's samples.",
        compact=True,
    )
    percentiles = ", ".join(f"{value:g} %" for value in data["campaign"]["percentiles"])
    return SectionContext(
        key="best",
        title="Best cells",
        lead=f"Percentiles computed per cell: {percentiles} (results.json).",
        blocks=(table,),
    )


def _replay(data: dict[str, Any]) -> SectionContext:
    primary = data["metrics"][0]
    cells = data["cells"]
    ranked = [
        (item["worst"] if item["worst"] is not None else float("inf"))
        * (1 if primary["lower_is_better"] else -1)
        for item in primary["cells"]
    ]
    grid_worst = int(np.argmax(ranked))
    chosen = list(dict.fromkeys([*data["best_cells"], grid_worst]))
    blocks: list[Any] = [
        Paragraph(
            Markup(
                "Each command reruns one sample with full traces: the cell's overrides "
                "(<code>--set</code>), its ε (<code>--epsilon</code>), its noise seed "
                "(<code>--noise-seed</code>) and, when the campaign disperses the disturbance, "
                "its scale and bias (<code>--disturbance-scale</code>, "
                "<code>--disturbance-bias</code>), written so that they are read back bit for "
                "bit. "
                "Primary metric: {label}."
            ).format(label=primary["label"])
        )
    ]
    ranks = {index: rank for rank, index in enumerate(data["best_cells"], start=1)}
    for index in chosen:
        record = primary["cells"][index]["worst_record"]
        role = f"rank {ranks[index]}" if index in ranks else "worst cell of the grid"
        title = f"Cell {index} ({role}): worst sample {record['sample']}"
        entries = [
            f"{_cell_text(cells[index])}",
            f"value {format_number(record['value'])}, ε = "
            + ", ".join(format_number(value) for value in record["epsilon"]),
            f"integration {step_text(cells[index]['step'])}",
        ]
        blocks.append(
            Subsection(
                title=title,
                anchor=f"replay-{index}",
                blocks=(BulletList(tuple(entries)), Preformatted(record["replay"])),
            )
        )
    return SectionContext(
        key="replay",
        title="Replay commands",
        lead="Rerun the worst case of a cell with pidob simulate.",
        blocks=tuple(blocks),
    )


def _provenance(result: CampaignResult, data: dict[str, Any], now: datetime) -> SectionContext:
    commit, dirty = git_commit()
    versions = package_versions(_VERSIONS)
    facts = [
        ("Campaign file", result.spec.origin),
        ("Fingerprint (SHA-256)", data["fingerprint"]),
        ("Generated", now.isoformat(timespec="seconds")),
        ("Commit", (commit or "not a git checkout") + (" (local changes)" if dirty else "")),
        (
            "Seeding",
            "sample j uses SeedSequence(seed).spawn(samples)[j] (common streams) or "
            ".spawn(cells)[cell].spawn(samples)[j] (independent); each factor has its own "
            "child stream, so results do not depend on chunking or executor",
        ),
        (
            "Store",
            f"format {STORE_FORMAT}: one Parquet file per chunk in chunks/ (row per sample, a "
            "column per input, metric and axis), written atomically; its metadata records the "
            "fingerprint, cell, sample range and integration step, which --resume checks",
        ),
        ("Versions", ", ".join(f"{name} {version}" for name, version in versions.items())),
    ]
    table = Subsection(
        title="Run identity",
        anchor="provenance-identity",
        blocks=(BulletList(tuple(Markup("<b>{}</b>: {}").format(k, v) for k, v in facts)),),
    )
    listing = Preformatted(result.spec.text or json.dumps(data["campaign"], indent=2))
    return SectionContext(
        key="provenance",
        title="Campaign definition and provenance",
        lead="The campaign file as given, and what identifies this run.",
        blocks=(table, Subsection("Campaign file", (listing,), anchor="provenance-file")),
    )


def render_campaign_html(
    result: CampaignResult, figures: dict[str, Figure], now: datetime | None = None
) -> str:
    """Render the campaign report page (self-contained HTML)."""
    moment = (now or datetime.now(UTC)).astimezone(UTC)
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    context = RenderContext(figures)
    sections = [
        _summary(data, context),
        _grid(data, context),
        _best(data, context),
        _replay(data),
        _provenance(result, data, moment),
    ]
    sections = [
        SectionContext(item.key, item.title, item.blocks, item.lead, number)
        for number, item in enumerate(sections, start=1)
    ]
    slug = result.spec.slug
    document = Document(
        title=f"Campaign: {result.spec.name}",
        heading=result.spec.name,
        description=result.spec.description,
        sections=sections,
        facts=[
            ("Campaign file", result.spec.origin),
            ("Generated", moment.isoformat(timespec="seconds")),
            ("Fingerprint", data["fingerprint"][:16] + "…"),
        ],
        links=[("PDF", f"{slug}.pdf"), ("results.json", "results.json")],
        subtitle="Campaign report",
    )
    page = render_html(document)
    # The shared stylesheet prints "Design review" in the running header; this page is a
    # campaign report (trusted constant CSS appended to the page's own style element).
    return page.replace("</style>", _RUNNING_HEADER + "</style>", 1)


def write_campaign_report(
    result: CampaignResult,
    folder: str | Path,
    *,
    pdf: bool = True,
    now: datetime | None = None,
) -> tuple[str, ...]:
    """Write ``index.html``, ``<name>.pdf``, ``results.json`` and the figures into ``folder``.

    The folder is built under a temporary name and renamed into place.

    Returns
    -------
    tuple of str
        The files written, relative to ``folder``.
    """
    figures = campaign_figures(result)
    html = render_campaign_html(result, figures, now)
    text = json.dumps(result.to_dict(), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    files: dict[str, bytes] = {
        "index.html": html.encode("utf-8"),
        "results.json": text.encode("utf-8"),
    }
    for figure in figures.values():
        files[f"figures/{figure.key}.svg"] = figure.svg
        files[f"figures/{figure.key}.png"] = figure.png
    if pdf:
        files[f"{result.spec.slug}.pdf"] = html_to_pdf(
            html, f"Campaign: {result.spec.name}", figures.values()
        )
    return tuple(sorted(write_folder(Path(folder), files)))
