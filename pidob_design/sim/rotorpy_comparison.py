"""A rotorpy flight beside the toolbox's own run of the same discrete controller.

:func:`compare_flight` flies the design in rotorpy
(:func:`~pidob_design.sim.rotorpy_flight.fly`) and simulates it with ``pidob simulate``'s
engine at the same controller rate and observer mismatch ε, so that the two differ only in the
plant; :class:`FlightComparison` holds both and their per-axis ratios.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.design.schema import AXES, Design
from pidob_design.display import html_block, html_table
from pidob_design.serialisation import Serialisable
from pidob_design.sim.engine import simulate
from pidob_design.sim.results import SimulationResult
from pidob_design.sim.rotorpy_flight import COMPARED_METRICS, FlightResult, fly

__all__ = ["FlightComparison", "compare_flight"]


def _ratio(flown: float | None, toolbox: float | None) -> float | None:
    if flown is None or toolbox is None or toolbox == 0:
        return None
    return flown / toolbox


@dataclass(frozen=True)
class FlightComparison(Serialisable):
    """A rotorpy flight side by side with the toolbox's run of the same discrete controller.

    Attributes
    ----------
    flight : FlightResult
    toolbox : SimulationResult
        ``simulate`` of the design at the flown rate (the design itself when it is sampled at
        that rate).
    toolbox_sample_rate_changed : bool
        True when the design runs in continuous time and the toolbox run was sampled at the
        flown rate so that both fly the same discrete controller.
    """

    flight: FlightResult
    toolbox: SimulationResult
    toolbox_sample_rate_changed: bool

    json_omitted = frozenset({"toolbox_sample_rate_changed"})
    json_properties = ("ratios", "compared_metrics", "notes")
    json_keys: ClassVar[dict[str, str]] = {"ratios": "ratio"}

    @property
    def compared_metrics(self) -> tuple[str, ...]:
        """The metrics compared (:data:`COMPARED_METRICS`)."""
        return COMPARED_METRICS

    @property
    def ratios(self) -> dict[str, dict[str, float | None]]:
        """flown / toolbox per axis and metric of :data:`COMPARED_METRICS` (None if undefined)."""
        flown = self.flight.metrics.to_dict()["axes"]
        toolbox = self.toolbox.metrics.to_dict()["axes"]
        return {
            axis: {key: _ratio(flown[axis][key], toolbox[axis][key]) for key in COMPARED_METRICS}
            for axis in AXES
        }

    @property
    def notes(self) -> tuple[str, ...]:
        """The flight's notes, then how the toolbox run was made."""
        extra = []
        if self.toolbox_sample_rate_changed:
            extra.append(
                f"toolbox run sampled at the same {self.flight.sample_rate:g} Hz "
                f"(pidob simulate --set simulation.sample_rate={self.flight.sample_rate:g})"
            )
        return (*self.flight.notes, *extra)

    def _repr_html_(self) -> str:
        flown = self.flight.metrics.to_dict()["axes"]
        toolbox = self.toolbox.metrics.to_dict()["axes"]
        ratios = self.ratios
        rows = [
            [f"{key} ({axis})", flown[axis][key], toolbox[axis][key], ratios[axis][key]]
            for key in COMPARED_METRICS
            for axis in AXES
        ]
        title = (
            f"{self.flight.design_name}: rotorpy {self.flight.rotorpy_version} flight against "
            f"the toolbox, controller {self.flight.controller} at {self.flight.sample_rate:g} Hz"
        )
        table = html_table(["metric", "rotorpy", "toolbox", "ratio"], rows)
        return html_block(title, table, notes=self.notes)


def compare_flight(
    design: Design,
    controller: str = "composite",
    *,
    sample_rate: float | None = None,
    aerodynamics: bool = True,
    baseline: bool = True,
    epsilon: ArrayLike | None = None,
    flyer: Callable[..., FlightResult] = fly,
) -> FlightComparison:
    """Fly the design in rotorpy and simulate it in the toolbox at the same controller rate.

    Parameters
    ----------
    design, controller, sample_rate, aerodynamics, baseline, epsilon
        As for :func:`fly`.
    flyer : callable
        Called as :func:`fly` is, and returning what it would (the report passes one that
        reads an earlier flight of the same inputs from its disk cache).

    Returns
    -------
    FlightComparison
    """
    flight = flyer(
        design, controller, sample_rate=sample_rate, aerodynamics=aerodynamics, baseline=baseline,
        epsilon=epsilon,
    )  # fmt: skip
    changed = design.simulation.sample_rate != flight.sample_rate
    toolbox_design = design
    if changed:
        simulation = design.simulation.with_sample_rate(flight.sample_rate)
        toolbox_design = replace(design, simulation=simulation)
    toolbox = simulate(
        toolbox_design, controller, epsilon=np.asarray(flight.epsilon), baseline=baseline
    )
    return FlightComparison(flight, toolbox, changed)
