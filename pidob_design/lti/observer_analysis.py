"""Analysis of one design's PI disturbance observer, axis by axis (docs/theory.md §3–5, §8).

:func:`analyze_observer` evaluates the closed forms of :mod:`pidob_design.lti.observer_metrics`
for each axis's (k1, k2), solves the Lyapunov equation for the d̂ noise variance, relates the
observer bandwidth to the backstepping loop's and, given a sample period, checks the
discretised observer. The result computes everything up front and exports on demand:
python-control objects, plain data and an HTML table.

Undefined quantities (those of an unstable or marginal axis, or a controller that is not
stable) are ``None`` here and ``null`` in JSON, never NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from pidob_design.design.schema import AXES, Controller, Design, noise_period
from pidob_design.display import format_cell, format_number, html_table
from pidob_design.errors import UsageError
from pidob_design.lazy import lazy_import
from pidob_design.lti.discrete import DiscreteCheck, check_discretisation
from pidob_design.lti.observer_metrics import evaluate_gains, lowpass_bandwidth, stability_class
from pidob_design.serialisation import Serialisable, finite_or_none
from pidob_design.symbolic import bridge

control = lazy_import("control")

__all__ = [
    "AxisAnalysis",
    "ObserverAnalysis",
    "analyze_observer",
    "controller_bandwidth",
    "design_noise_intensity",
]

TRANSFER_FUNCTIONS: tuple[str, ...] = ("d_to_dhat", "d_to_e", "zeta_to_e", "noise_to_dhat")
_SIGNALS = {
    "d_to_dhat": ("d", "dhat"),
    "d_to_e": ("d", "e"),
    "zeta_to_e": ("zeta", "e"),
    "noise_to_dhat": ("n", "dhat"),
}


def controller_bandwidth(alpha_odd: float, alpha_even: float) -> float | None:
    """−3 dB bandwidth of the backstepping loop e → z1 = −1/((s + α1)(s + α2 − α1)), rad/s.

    The loop is normalised by its DC gain, so it is c0/(s² + c1 s + c0) with the bridge's
    coefficients c1 = α2, c0 = α1(α2 − α1) (docs/theory.md §8). This is the constant-gain law of the
    paper's simulation; under the switching law α2 = β/|z2| the loop is not linear and this
    figure describes the α2 given in the design only.

    Returns
    -------
    float or None
        ``None`` unless α1 > 0 and α2 > α1 (the loop is not stable).
    """
    numerator, denominator = bridge.backstepping_transfer_coefficients(alpha_odd, alpha_even)
    if numerator.shape[-1] != 1:  # pragma: no cover - a derivation change
        raise ArithmeticError("e → z1 is expected to have a constant numerator")
    if not (alpha_odd > 0.0 and alpha_even > alpha_odd):
        return None
    return finite_or_none(lowpass_bandwidth(denominator[1], denominator[2]))


def _controllable_realisation(
    numerator: np.ndarray, denominator: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Controllable canonical (A, B, C) of a strictly proper b(s)/a(s) with monic a(s)."""
    order = denominator.size - 1
    A = np.eye(order, k=1)
    A[-1, :] = -denominator[:0:-1]
    B = np.zeros((order, 1))
    B[-1, 0] = 1.0
    padded = np.concatenate([np.zeros(order - numerator.size), numerator])
    return A, B, padded[::-1].reshape(1, order)


def _noise_variance(k1: float, k2: float, intensity: float) -> float | None:
    """Var d̂ for white rate noise of intensity W, from A X + X Aᵀ + W B Bᵀ = 0 on n → d̂."""
    if not (k1 > 0.0 and k2 > 0.0):
        return None
    numerator, denominator = bridge.transfer_function_coefficients("noise_to_dhat", k1, k2)
    A, B, C = _controllable_realisation(numerator, denominator)
    covariance = scipy.linalg.solve_continuous_lyapunov(A, -intensity * (B @ B.T))
    return float((C @ covariance @ C.T)[0, 0])


@dataclass(frozen=True)
class AxisAnalysis(Serialisable):
    """The observer of one axis: poles, frequency and time-domain figures of merit.

    Attributes
    ----------
    axis : str
        ``"roll"``, ``"pitch"`` or ``"yaw"``.
    k1, k2 : float
        Gains in 1/s and 1/s².
    poles : tuple of two complex
        Roots of s² + k1 s + k2 in rad/s.
    stability : {"stable", "marginal", "unstable"}
        Classification of the error dynamics.
    natural_frequency : float or None
        ωn = √k2 in rad/s.
    damping_ratio : float or None
        ζ = k1/(2√k2).
    bandwidth : float or None
        −3 dB bandwidth of d → d̂ in rad/s (python-control/MATLAB definition).
    rejection_bandwidth : float or None
        Frequency in rad/s where |e/d| crosses −3 dB from below.
    ramp_error : float or None
        Steady |e| per unit ramp slope (k1/k2), s.
    noise_peak_gain, noise_peak_frequency : float or None
        Peak of |n → d̂| (k2/k1, in 1/s) and where it occurs (√k2, rad/s).
    noise_intensity : float
        Two-sided intensity W of the white rate noise, (rad/s)²·s.
    noise_variance : float or None
        Variance of d̂ for that noise, (rad/s²)², from a Lyapunov solve.
    peak_gain_zeta_to_e : float or None
        ‖h‖₁ of ζ → e in s: exact worst case |e| per unit bound on |ḋ| (docs/theory.md §7).
    settling_time : float or None
        2 % settling time of e after a step in d, s.
    dhat_peaking, dhat_peaking_time : float or None
        max |d̂| per unit initial rate error |ω(0) − ω̂(0)| in 1/s, and its time in s.
    controller_bandwidth : float or None
        −3 dB bandwidth of the backstepping loop e → z1 in rad/s.
    separation_ratio : float or None
        ``bandwidth / controller_bandwidth``.
    discrete : DiscreteCheck or None
        Discretisation check at the sample period, if one was given.
    """

    axis: str
    k1: float
    k2: float
    poles: tuple[complex, complex]
    stability: str
    natural_frequency: float | None
    damping_ratio: float | None
    bandwidth: float | None
    rejection_bandwidth: float | None
    ramp_error: float | None
    noise_peak_gain: float | None
    noise_peak_frequency: float | None
    noise_intensity: float
    noise_variance: float | None
    peak_gain_zeta_to_e: float | None
    settling_time: float | None
    dhat_peaking: float | None
    dhat_peaking_time: float | None
    controller_bandwidth: float | None
    separation_ratio: float | None
    discrete: DiscreteCheck | None = None

    json_keys: ClassVar[dict[str, str]] = {"natural_frequency": "wn", "damping_ratio": "zeta"}
    json_omitted = frozenset({"axis", "noise_intensity"})
    json_optional = frozenset({"discrete"})
    json_properties = ("stable",)

    @property
    def stable(self) -> bool:
        """Whether the error dynamics are asymptotically stable (k1 > 0 and k2 > 0)."""
        return self.stability == "stable"

    def to_statespace(self) -> control.StateSpace:
        """Per-axis error dynamics ẋ = A x + B ζ, x = (η, e), output x (paper eq. 4)."""
        A, B = bridge.observer_error_matrices(self.k1, self.k2)
        return control.ss(
            A,
            B,
            np.eye(2),
            np.zeros((2, 1)),
            inputs=["zeta"],
            outputs=["eta", "e"],
            states=["eta", "e"],
            name=f"observer_error_{self.axis}",
        )

    def transfer_functions(self) -> dict[str, control.TransferFunction]:
        """The four per-axis transfer functions (docs/theory.md §4) from the bridge's coefficients.

        Keys: ``d_to_dhat``, ``d_to_e``, ``zeta_to_e``, ``noise_to_dhat``.
        """
        result = {}
        for name in TRANSFER_FUNCTIONS:
            numerator, denominator = bridge.transfer_function_coefficients(name, self.k1, self.k2)
            source, target = _SIGNALS[name]
            result[name] = control.tf(
                numerator.tolist(),
                denominator.tolist(),
                inputs=source,
                outputs=target,
                name=f"{name}_{self.axis}",
            )
        return result


# Rows of the human-readable table: (attribute, label, unit).
ANALYSIS_ROWS: tuple[tuple[str, str, str], ...] = (
    ("k1", "k1", "1/s"),
    ("k2", "k2", "1/s²"),
    ("poles", "poles", "rad/s"),
    ("stability", "stability", ""),
    ("natural_frequency", "natural frequency ωn", "rad/s"),
    ("damping_ratio", "damping ratio ζ", ""),
    ("bandwidth", "bandwidth d→d̂ (−3 dB)", "rad/s"),
    ("rejection_bandwidth", "rejection bandwidth e/d", "rad/s"),
    ("ramp_error", "ramp error per unit slope", "s"),
    ("noise_peak_gain", "noise peak gain n→d̂", "1/s"),
    ("noise_peak_frequency", "noise peak frequency", "rad/s"),
    ("noise_variance", "d̂ noise variance", "(rad/s²)²"),
    ("peak_gain_zeta_to_e", "peak gain ‖h‖₁ ζ→e", "s"),
    ("settling_time", "2 % settling time", "s"),
    ("dhat_peaking", "d̂ peaking per unit η(0)", "1/s"),
    ("dhat_peaking_time", "d̂ peaking time", "s"),
    ("controller_bandwidth", "backstepping bandwidth", "rad/s"),
    ("separation_ratio", "separation ratio", ""),
)


@dataclass(frozen=True)
class ObserverAnalysis(Serialisable):
    """Observer analysis of a design, one :class:`AxisAnalysis` per axis (roll, pitch, yaw).

    Attributes
    ----------
    design_name : str or None
        Name of the analysed design (``None`` for bare gains).
    axes : tuple of three AxisAnalysis
        Roll, pitch and yaw.
    sample_period : float or None
        Ts in s of the discrete check, if any.
    noise_intensity : float
        White rate-noise intensity used for the variance, (rad/s)²·s.
    """

    design_name: str | None
    axes: tuple[AxisAnalysis, AxisAnalysis, AxisAnalysis]
    sample_period: float | None
    noise_intensity: float

    json_keys: ClassVar[dict[str, str]] = {"design_name": "design", "sample_period": "ts"}
    json_keyed: ClassVar[dict[str, str]] = {"axes": "axis"}
    json_properties = ("stable",)

    @property
    def stable(self) -> bool:
        """Whether every axis is asymptotically stable."""
        return all(axis.stable for axis in self.axes)

    def axis(self, name: str) -> AxisAnalysis:
        """The analysis of axis ``name`` (``"roll"``, ``"pitch"`` or ``"yaw"``)."""
        if name not in AXES:
            raise UsageError(f"axis: expected one of {', '.join(AXES)}, got {name!r}")
        return self.axes[AXES.index(name)]

    def to_statespace(self) -> control.StateSpace:
        """The 6-state error dynamics ẋ = A x + B ζ, x = (η_x, η_y, η_z, e_x, e_y, e_z).

        A = [[−L1, I3], [−L2, 0]] and B = [0; I3] (paper eq. 4), assembled from the bridge's
        per-axis matrices; the output is the full state.
        """
        A = np.zeros((6, 6))
        B = np.zeros((6, 3))
        for index, axis in enumerate(self.axes):
            A_axis, B_axis = bridge.observer_error_matrices(axis.k1, axis.k2)
            rows = [index, index + 3]
            A[np.ix_(rows, rows)] = A_axis
            B[rows, index] = B_axis[:, 0]
        labels = [f"eta_{axis}" for axis in AXES] + [f"e_{axis}" for axis in AXES]
        return control.ss(
            A,
            B,
            np.eye(6),
            np.zeros((6, 3)),
            inputs=[f"zeta_{axis}" for axis in AXES],
            outputs=labels,
            states=labels,
            name="observer_error",
        )

    def transfer_functions(self, axis: str = "roll") -> dict[str, control.TransferFunction]:
        """The four transfer functions of one axis; see :meth:`AxisAnalysis.transfer_functions`."""
        return self.axis(axis).transfer_functions()

    def table_rows(self) -> list[tuple[str, str, list[str]]]:
        """(label, unit, one cell per axis) for each row of the human-readable table."""
        values = [
            (label, unit, [getattr(axis, attribute) for axis in self.axes])
            for attribute, label, unit in ANALYSIS_ROWS
        ]
        if self.sample_period is not None:
            checks = [axis.discrete for axis in self.axes]
            values += [
                ("Euler spectral radius", "", [c.euler_spectral_radius for c in checks]),
                ("Euler largest stable Ts", "s", [c.euler_largest_stable_period for c in checks]),
                ("ZOH spectral radius", "", [c.zoh_spectral_radius for c in checks]),
            ]
        return [
            (label, unit, [format_cell(cell, 6, plain=True) for cell in cells])
            for label, unit, cells in values
        ]

    def _repr_html_(self) -> str:
        caption = f"Observer analysis: {self.design_name or 'observer gains'}"
        if self.sample_period is not None:
            caption += f", Ts = {format_number(self.sample_period, 6)} s"
        rows = [(label, unit, *cells) for label, unit, cells in self.table_rows()]
        return html_table(("quantity", "unit", *AXES), rows, caption=caption)


def _gain_vector(value: ArrayLike, name: str) -> tuple[float, float, float]:
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = np.full(3, float(array))
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise UsageError(f"{name}: expected a finite number or three (roll, pitch, yaw)")
    return (float(array[0]), float(array[1]), float(array[2]))


def design_noise_intensity(design: Design) -> float:
    """W = σ² h of the design's gyro noise (σ per sample, update period h), or 1 if none.

    A white sequence of std σ every h s has the two-sided intensity W = σ²h (rad/s)²·s; with
    the gyro given as a one-sided density D (``simulation.noise.gyro_density``,
    σ = D/√(2h)) this is W = D²/2 whatever h.
    """
    simulation = design.simulation
    sigma = simulation.noise.gyro
    period = noise_period(simulation.sample_rate, simulation.step)
    if sigma <= 0.0 or period is None:  # no noise in continuous time with step "auto"
        return 1.0
    return sigma * sigma * period


def analyze_observer(
    source: Design | ArrayLike,
    k2: ArrayLike | None = None,
    *,
    sample_period: float | None = None,
    noise_intensity: float | None = None,
    controller: Controller | None = None,
) -> ObserverAnalysis:
    """Analyse the observer of a design, or of bare gains, on every axis.

    Parameters
    ----------
    source : Design or array_like
        A design (its resolved per-axis gains and its controller are used), or k1 in 1/s: a
        number for all axes or three values (roll, pitch, yaw); then ``k2`` is required.
    k2 : array_like, optional
        k2 in 1/s² when ``source`` is k1.
    sample_period : float, optional
        Ts in s for the discrete check. For a design it defaults to 1/sample_rate when the
        design's simulation has one; otherwise no check is made.
    noise_intensity : float, optional
        Two-sided intensity W of white rate noise, (rad/s)²·s, E[n(t)n(t+τ)] = W δ(τ). For a
        design with gyro noise σ per sample it defaults to σ²·h, h the observer update period
        (1/sample_rate, else the integration step); otherwise to 1.
    controller : Controller, optional
        Backstepping gains for the separation ratio (a design's own controller by default).

    Returns
    -------
    ObserverAnalysis

    Raises
    ------
    UsageError
        If the gains are malformed, ``k2`` is missing or given with a design, or
        ``sample_period`` or ``noise_intensity`` is not positive.

    Examples
    --------
    >>> analysis = analyze_observer(10.0, 100.0)
    >>> round(analysis.axis("roll").bandwidth, 4)
    12.7119
    """
    name = None
    if isinstance(source, Design):
        if k2 is not None:
            raise UsageError("k2: give either a design or gains, not both")
        name = source.name
        k1_values, k2_values = source.observer.k1, source.observer.k2
        controller = controller if controller is not None else source.controller
        if sample_period is None and source.simulation.sample_rate:
            sample_period = 1.0 / source.simulation.sample_rate
        if noise_intensity is None:
            noise_intensity = design_noise_intensity(source)
    else:
        if k2 is None:
            raise UsageError("k2: required when k1 is given as a number")
        k1_values, k2_values = _gain_vector(source, "k1"), _gain_vector(k2, "k2")
    noise_intensity = 1.0 if noise_intensity is None else float(noise_intensity)
    if not (math.isfinite(noise_intensity) and noise_intensity > 0.0):
        raise UsageError(
            f"noise_intensity: must be a finite positive number, got {noise_intensity}"
        )
    if sample_period is not None and not (math.isfinite(sample_period) and sample_period > 0.0):
        raise UsageError(f"sample_period: must be a finite positive number, got {sample_period}")

    metrics = evaluate_gains(np.asarray(k1_values), np.asarray(k2_values))
    classes = stability_class(metrics.k1, metrics.k2)
    axes = []
    for index, axis_name in enumerate(AXES):
        k1, k2_axis = float(metrics.k1[index]), float(metrics.k2[index])
        loop = None if controller is None else controller_bandwidth(*controller.axis_gains(index))
        bandwidth = finite_or_none(metrics.bandwidth[index])
        separation = None if loop is None or bandwidth is None else bandwidth / loop
        poles = tuple(complex(pole) for pole in metrics.poles[index])
        axes.append(
            AxisAnalysis(
                axis=axis_name,
                k1=k1,
                k2=k2_axis,
                poles=poles,
                stability=str(classes[index]),
                natural_frequency=finite_or_none(metrics.natural_frequency[index]),
                damping_ratio=finite_or_none(metrics.damping_ratio[index]),
                bandwidth=bandwidth,
                rejection_bandwidth=finite_or_none(metrics.rejection_bandwidth[index]),
                ramp_error=finite_or_none(metrics.ramp_error[index]),
                noise_peak_gain=finite_or_none(metrics.noise_peak_gain[index]),
                noise_peak_frequency=finite_or_none(metrics.noise_peak_frequency[index]),
                noise_intensity=noise_intensity,
                noise_variance=_noise_variance(k1, k2_axis, noise_intensity),
                peak_gain_zeta_to_e=finite_or_none(metrics.peak_gain_zeta_to_e[index]),
                settling_time=finite_or_none(metrics.settling_time[index]),
                dhat_peaking=finite_or_none(metrics.dhat_peaking[index]),
                dhat_peaking_time=finite_or_none(metrics.dhat_peaking_time[index]),
                controller_bandwidth=loop,
                separation_ratio=separation,
                discrete=None
                if sample_period is None
                else check_discretisation(poles, float(sample_period)),
            )
        )
    return ObserverAnalysis(
        design_name=name,
        axes=tuple(axes),  # type: ignore[arg-type]
        sample_period=None if sample_period is None else float(sample_period),
        noise_intensity=noise_intensity,
    )
