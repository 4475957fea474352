"""Design-facing views: the derivation summary (``pidob derive``) and the audit of a design.

The expressions come from the cached derivations as strings; the values, when gains are given,
come from :mod:`.bridge`. Keys: ``char_poly``, ``eigenvalues``, ``natural_frequency``,
``damping_ratio``, ``transfer_functions`` (``d_to_dhat``, ``d_to_e``, ``zeta_to_e``,
``noise_to_dhat``), ``rho_limits`` (keyed by law), ``backstepping``, ``switching_law``,
``mismatch`` and, for a design, ``values``; ``latex`` on request.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp

from pidob_design.errors import UsageError
from pidob_design.symbolic import bridge
from pidob_design.symbolic.audit import PAPER_CLAIMS, AuditReport, PaperClaims, audit_paper
from pidob_design.symbolic.backstepping import backstepping_error_dynamics, switching_law_dynamics
from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.mismatch import inertia_mismatch
from pidob_design.symbolic.observer import (
    AXIS_LABELS,
    TRANSFER_FUNCTION_NAMES,
    observer_error_dynamics,
)
from pidob_design.symbolic.scaling import SCALING_LAWS, base_gain_1, base_gain_2, scaling_law
from pidob_design.symbolic.serialise import json_safe

__all__ = ["derivation_summary", "design_audit", "design_derivation_summary"]

_AXIS_NAMES = ("roll", "pitch", "yaw")


def _axis_values(k1: float, k2: float, alpha_odd: float, alpha_even: float) -> dict[str, Any]:
    transfer_functions = {}
    for name in TRANSFER_FUNCTION_NAMES:
        numerator, denominator = bridge.transfer_function_coefficients(name, k1, k2)
        transfer_functions[name] = {"numerator": numerator, "denominator": denominator}
    peak_frequency, peak_gain = bridge.observer_noise_peak(k1, k2)
    rho_limits = {}
    for law in SCALING_LAWS:
        derivation = scaling_law(law)
        at_base = {base_gain_1: k1, base_gain_2: k2}
        rho_limits[law] = {
            "eigenvalue_limits": [sp.N(v.subs(at_base)) for v in derivation.limits],
            "ramp_error_limit_per_slope": sp.N(
                derivation.ramp_steady_error_limit.subs(at_base).subs(sp.Symbol("a", real=True), 1)
            ),
            "bandwidth_limit": sp.N(derivation.bandwidth_limit.subs(at_base)),
        }
    poles = bridge.backstepping_poles(alpha_odd, alpha_even)
    stable = bool(np.max(poles) < 0)
    return {
        "k1": k1,
        "k2": k2,
        "eigenvalues": bridge.observer_poles(k1, k2),
        "natural_frequency": bridge.observer_natural_frequency(k1, k2),
        "damping_ratio": bridge.observer_damping_ratio(k1, k2),
        "bandwidth": bridge.observer_bandwidth(k1, k2),
        "noise_peak_frequency": peak_frequency,
        "noise_peak_gain": peak_gain,
        "ramp_error_per_slope": bridge.observer_ramp_error(k1, k2),
        "transfer_functions": transfer_functions,
        "rho_limits": rho_limits,
        "backstepping": {
            "alpha": [alpha_odd, alpha_even],
            "poles": poles,
            "stable": stable,
            "error_to_z1_l1_norm": bridge.backstepping_l1_norm(alpha_odd, alpha_even)
            if stable
            else None,
        },
    }


def derivation_summary(
    k1: Sequence[float] | float | None = None,
    k2: Sequence[float] | float | None = None,
    alpha: Sequence[float] | None = None,
    *,
    include_latex: bool = False,
) -> dict[str, Any]:
    """Return the derived expressions as strings and, when gains are given, their values.

    Parameters
    ----------
    k1, k2 : float or sequence of three floats, optional
        Observer gains in 1/s and 1/s², per axis or shared. Give both or neither.
    alpha : sequence of six floats, optional
        Backstepping gains α1 … α6 in 1/s (required with ``k1``/``k2``).
    include_latex : bool
        Add the LaTeX strings of :func:`.latex.derivation_latex` under ``latex``.

    Returns
    -------
    dict
        JSON-safe (complex numbers as [re, im], infinities as strings).

    Raises
    ------
    UsageError
        If only one of ``k1``, ``k2`` is given, or ``alpha`` does not have six entries.
    """
    observer = observer_error_dynamics()
    summary: dict[str, Any] = observer.to_dict()
    summary["rho_limits"] = {law: scaling_law(law).to_dict() for law in SCALING_LAWS}
    summary["backstepping"] = backstepping_error_dynamics().to_dict()
    summary["switching_law"] = switching_law_dynamics().to_dict()
    summary["mismatch"] = inertia_mismatch().to_dict()
    if (k1 is None) != (k2 is None):
        raise UsageError("k1, k2: give both observer gains or neither")
    if k1 is not None:
        if alpha is None or len(alpha) != 6:
            raise UsageError(f"alpha: expected six gains α1…α6, got {alpha!r}")
        k1_axes = np.broadcast_to(np.asarray(k1, dtype=float), (3,))
        k2_axes = np.broadcast_to(np.asarray(k2, dtype=float), (3,))
        summary["values"] = {
            name: _axis_values(
                float(k1_axes[i]), float(k2_axes[i]), float(alpha[2 * i]), float(alpha[2 * i + 1])
            )
            for i, name in enumerate(_AXIS_NAMES)
        }
        summary["axes"] = dict(zip(_AXIS_NAMES, AXIS_LABELS, strict=True))
    if include_latex:
        summary["latex"] = dict(derivation_latex())
    return json_safe(summary)


def design_derivation_summary(design: Any, *, include_latex: bool = False) -> dict[str, Any]:
    """:func:`derivation_summary` for a :class:`pidob_design.design.Design`."""
    return derivation_summary(
        design.observer.k1,
        design.observer.k2,
        design.controller.alpha,
        include_latex=include_latex,
    )


def design_audit(
    design: Any,
    *,
    claims: PaperClaims = PAPER_CLAIMS,
    error_bound: float | Sequence[float] = 0.0,
    settling_time: float | Sequence[float] = float("nan"),
) -> AuditReport:
    """:func:`.audit.audit_paper` at the gains and set-up of a design.

    The paper's claims are kept, except that the constant-gain item checks the design's
    α1 … α6 instead of the paper's.

    Parameters
    ----------
    design : pidob_design.design.Design
    claims : PaperClaims
    error_bound : float or sequence of three floats
        Bound b_e on |e| in rad/s² per axis (NaN where none) for the switching-law region;
        the design's own is ``pidob_design.lti.bounds.compute_bounds(design).error_bounds``.
    settling_time : float or sequence of three floats
        t_e in s per axis, the reading of the paper's t_e (NaN where unknown).
    """
    rotor = design.vehicle.rotor
    rotor_data = (
        (rotor.thrust_coefficient, rotor.radius, rotor.air_density)
        if rotor is not None
        else (0.008, 0.15, 1.225)
    )
    return audit_paper(
        design.observer.k1,
        design.observer.k2,
        claims=claims.with_changes(simulation_alpha=tuple(design.controller.alpha)),
        beta=design.controller.beta,
        error_bound=error_bound,
        settling_time=settling_time,
        initial_attitude=design.simulation.initial_attitude,
        initial_rates=design.simulation.initial_rates,
        target=design.simulation.target,
        rotor=rotor_data,
    )
