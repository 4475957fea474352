"""The design schema: frozen dataclasses for everything a design file can say.

Units are SI throughout: inertia in kg·m², angles in rad, rates in rad/s, disturbances
(angular accelerations, paper eq. 1) in rad/s², disturbance rates ζ = ḋ (paper eq. 2) in
rad/s³, observer gains k1 in 1/s and k2 in 1/s², controller gains α in 1/s.

:class:`Design` gathers one table each, defined by concept and importable from here as well:
:mod:`~pidob_design.design.vehicle` (``[vehicle]``, the axes),
:mod:`~pidob_design.design.gains` (``[observer]``, ``[controller]``),
:mod:`~pidob_design.design.disturbance` (``[disturbance]``, ``[mismatch]``),
:mod:`~pidob_design.design.simulation` (``[simulation]`` with its noise and divergence rule,
``[montecarlo]``), :mod:`~pidob_design.design.requirement_table` (``[requirements]``) and
:mod:`~pidob_design.design.report_options` (``[report]``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, fields
from typing import Any

from pidob_design.design.disturbance import (
    DISTURBANCE_MODELS,
    TERM_KINDS,
    Disturbance,
    DisturbanceTerm,
    Mismatch,
)
from pidob_design.design.expression import SafeExpression
from pidob_design.design.gains import (
    CONTROL_LAWS,
    SWITCHING_VARIANTS,
    Controller,
    Observer,
    ObserverScaling,
    ScalingLaw,
)
from pidob_design.design.laws import SCALING_LAWS
from pidob_design.design.limits import check_run_size
from pidob_design.design.report_options import REPORT_SECTIONS, ReportOptions
from pidob_design.design.requirement_table import Requirements
from pidob_design.design.simulation import (
    AUTO_STEP,
    DEFAULT_TOLERANCE,
    GYRO_DENSITY_TOLERANCE,
    KINEMATICS,
    Divergence,
    MonteCarlo,
    Noise,
    Simulation,
    check_step,
    gyro_density_conflict,
    gyro_std_from_density,
    noise_period,
)
from pidob_design.design.validation import FieldChecker, describe_value
from pidob_design.design.vehicle import AXES, CONFIGURATIONS, RotorData, Vector3, Vehicle
from pidob_design.errors import DesignError

__all__ = [
    "AUTO_STEP",
    "AXES",
    "CONFIGURATIONS",
    "CONTROL_LAWS",
    "DEFAULT_TOLERANCE",
    "DISTURBANCE_MODELS",
    "GYRO_DENSITY_TOLERANCE",
    "KINEMATICS",
    "REPORT_SECTIONS",
    "SCALING_LAWS",
    "SWITCHING_VARIANTS",
    "TERM_KINDS",
    "Controller",
    "Design",
    "DesignSource",
    "Disturbance",
    "DisturbanceTerm",
    "Divergence",
    "Mismatch",
    "MonteCarlo",
    "Noise",
    "Observer",
    "ObserverScaling",
    "ReportOptions",
    "Requirements",
    "RotorData",
    "ScalingLaw",
    "Simulation",
    "Vector3",
    "Vehicle",
    "check_design_name",
    "check_step",
    "gyro_density_conflict",
    "gyro_std_from_density",
    "noise_period",
]


def check_design_name(name: Any) -> str:
    """Return ``name`` if it is a non-empty string, else refuse it under ``name``."""
    if not isinstance(name, str) or not name.strip():
        raise DesignError("name", "required but missing or empty")
    return name


def _plain(value: Any) -> Any:
    """Convert dataclasses, tuples and expressions into TOML/JSON-ready values, dropping None."""
    if isinstance(value, SafeExpression):
        return value.text
    if hasattr(value, "__dataclass_fields__"):
        return {
            item.name: _plain(getattr(value, item.name))
            for item in fields(value)
            if getattr(value, item.name) is not None and item.metadata.get("export", True)
        }
    if isinstance(value, tuple | list):
        return [_plain(item) for item in value if item is not None]
    return value


@dataclass(frozen=True)
class DesignSource:
    """Where a design came from, for the report's provenance section.

    Attributes
    ----------
    origin : str
        File path or ``preset:<name>``.
    text : str
        The file exactly as given.
    sha256 : str
        SHA-256 of ``text`` encoded as UTF-8.
    preset : str or None
        The preset the file builds on.
    overrides : tuple of str
        The ``--set`` overrides applied, in order.
    """

    origin: str
    text: str
    sha256: str
    preset: str | None = None
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class Design:
    """A complete, validated design: everything the analysis, bounds and simulation need."""

    name: str
    vehicle: Vehicle
    observer: Observer
    controller: Controller
    description: str = ""
    disturbance: Disturbance = field(default_factory=Disturbance)
    mismatch: Mismatch = field(default_factory=Mismatch)
    simulation: Simulation = field(default_factory=Simulation)
    montecarlo: MonteCarlo = field(default_factory=MonteCarlo)
    requirements: Requirements = field(default_factory=Requirements)
    report: ReportOptions = field(default_factory=ReportOptions)
    source: DesignSource | None = field(default=None, compare=False, metadata={"export": False})

    def __post_init__(self) -> None:
        check_design_name(self.name)
        check = FieldChecker(self, "")
        for name, kind in (
            ("vehicle", Vehicle),
            ("observer", Observer),
            ("controller", Controller),
            ("disturbance", Disturbance),
            ("mismatch", Mismatch),
            ("simulation", Simulation),
            ("montecarlo", MonteCarlo),
            ("requirements", Requirements),
            ("report", ReportOptions),
        ):
            check.instance_of(name, kind)
        if not isinstance(self.description, str):
            check.fail("description", f"expected a string, got {describe_value(self.description)}")
        simulation = self.simulation
        check_run_size(
            simulation.duration,
            simulation.largest_step,
            simulation.sample_rate,
            self.montecarlo.samples,
            automatic=simulation.explicit_step is None,
        )

    @property
    def slug(self) -> str:
        """File-system-safe form of the name, used for output folders."""
        slug = re.sub(r"[^A-Za-z0-9._-]+", "-", self.name).strip("-.")
        return slug or "design"

    def to_dict(self) -> dict[str, Any]:
        """Return the resolved design as plain data, the form ``pidob show`` prints."""
        data = _plain(self)
        if self.disturbance.expression is not None:
            data["disturbance"]["expression"] = dict(
                zip(AXES, (item.text for item in self.disturbance.expression), strict=True)
            )
        return data
