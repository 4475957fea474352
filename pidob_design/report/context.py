"""The render context: numbering of figures and tables, and equation typesetting.

Section renderers run in reading order and ask the context for each figure, table and equation
as they place it, so "Figure N" and "Table N" count in the order a reader meets them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from markupsafe import Markup

from pidob_design.report.blocks import Cell, EquationBlock, FigureBlock, Table, Text
from pidob_design.report.equations import equation_svg
from pidob_design.report.figures import Figure

__all__ = ["RenderContext"]


class RenderContext:
    """Hands out numbered figures and tables and typeset equations to section renderers.

    Parameters
    ----------
    figures : Mapping[str, Figure]
        Every figure drawn for this report, by key.
    """

    def __init__(self, figures: Mapping[str, Figure]) -> None:
        self._figures = dict(figures)
        self._figure_numbers: dict[str, int] = {}
        self._table_count = 0

    @property
    def placed_figures(self) -> tuple[str, ...]:
        """Keys of the figures placed so far, in number order."""
        return tuple(self._figure_numbers)

    def has_figure(self, key: str) -> bool:
        """Whether a figure ``key`` was drawn."""
        return key in self._figures

    def figure(self, key: str) -> FigureBlock:
        """Place figure ``key``; it gets the next number (or keeps the one it has).

        Raises
        ------
        KeyError
            If no figure ``key`` was drawn.
        """
        figure = self._figures[key]
        number = self._figure_numbers.setdefault(key, len(self._figure_numbers) + 1)
        return FigureBlock(
            key=key,
            number=number,
            caption=figure.caption,
            data_uri=figure.data_uri,
            alt=figure.alt,
            width_percent=figure.width_percent,
        )

    def table(
        self,
        caption: Text,
        header: Sequence[str],
        rows: Sequence[Sequence[Cell | str | Markup]],
        *,
        notes: Text = "",
        widths: Sequence[str] = (),
        compact: bool = False,
    ) -> Table:
        """Build the next numbered table; plain strings become cells."""
        self._table_count += 1
        body = tuple(
            tuple(item if isinstance(item, Cell) else Cell(item) for item in row) for row in rows
        )
        return Table(
            caption=caption,
            header=tuple(header),
            rows=body,
            number=self._table_count,
            notes=notes,
            widths=tuple(widths),
            compact=compact,
        )

    @staticmethod
    def equation(latex: str, tag: str = "", note: Text = "") -> EquationBlock:
        """Typeset ``latex`` as a displayed equation with an optional tag such as "(4)"."""
        return EquationBlock(svg=equation_svg(latex), tag=tag, note=note)
