"""Vectorised closed-form metrics of the per-axis observer error dynamics (docs/theory.md §3–5).

Per axis the error x = (η, e) obeys ẋ = A x + B ζ with characteristic polynomial
s² + k1 s + k2 (paper eq. 4), so ωn = √k2 and ζ_d = k1/(2√k2). Every metric here is a
closed form evaluated on whole arrays of gains, which is what makes ρ sweeps and k1–k2 maps
over 10⁵ points cheap. Poles, ωn, ζ_d, the d → d̂ bandwidth, the noise peak and the ramp error
come from the symbolic layer through :mod:`pidob_design.symbolic.bridge`; ‖h‖₁ of ζ → e comes
from :mod:`pidob_design.lti.peak_gain`. The remaining closed forms are derived in the docstrings
below, written in the dimensionless y = ω²/ωn² so that gains from 1e-6 to 1e6 keep full
precision.

Undefined values are NaN in the arrays: every metric that presumes a decaying error (all but
the poles, ωn and ζ_d) is NaN unless the observer is asymptotically stable (k1 > 0 and k2 > 0,
the Routh–Hurwitz condition for a quadratic). ``to_dict`` turns NaN into ``None``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.requirements import METRIC_UNITS
from pidob_design.lti.discrete import euler_stability_limit
from pidob_design.lti.peak_gain import zeta_to_error_l1_norm
from pidob_design.serialisation import Serialisable
from pidob_design.symbolic import bridge

__all__ = [
    "BANDWIDTH_LEVEL",
    "SETTLING_THRESHOLD",
    "GainMetrics",
    "dhat_peaking",
    "evaluate_gains",
    "lowpass_bandwidth",
    "observer_poles",
    "rejection_bandwidth",
    "settling_time",
    "stability_class",
]

FloatArray = NDArray[np.float64]

BANDWIDTH_LEVEL: float = 10.0 ** (-3.0 / 10.0)
"""|G|² at the −3 dB point (python-control and MATLAB ``bandwidth`` use dbdrop = −3 exactly)."""

SETTLING_THRESHOLD: float = 0.02
"""Band of the settling time, as a fraction of the step size (2 %)."""

_LOG_THRESHOLD = math.log(1.0 / SETTLING_THRESHOLD)


def _critical_settling(threshold: float) -> float:
    """u > 0 with (1 + u)e^{−u} = threshold, i.e. u = −1 − W₋₁(−threshold/e).

    ωn·t_s of a critically damped error. Newton on g(u) = ln(1 + u) − u − ln(threshold), which
    is concave and decreasing for u > 0, converges monotonically from any start right of the
    root; (1 + u)e^{−u} ≤ 1.25 e^{−u/2} puts u₀ = 2 ln(1.25/threshold) there. Computed here
    rather than with scipy.special.lambertw, which would load scipy.special at start-up.
    """
    root = 2.0 * math.log(1.25 / threshold)
    for _ in range(100):
        step = (math.log1p(root) - root - math.log(threshold)) * (1.0 + root) / root
        root += step
        if abs(step) <= 1e-15 * root:
            break
    return root


_CRITICAL_SETTLING = _critical_settling(SETTLING_THRESHOLD)


def _readonly(array: ArrayLike, dtype: type = float) -> NDArray:
    result = np.array(array, dtype=dtype, copy=True)
    result.setflags(write=False)
    return result


def observer_poles(k1: ArrayLike, k2: ArrayLike) -> NDArray[np.complex128]:
    """Poles of s² + k1 s + k2 from the bridge, for any real gains, without cancellation.

    The bridge computes −k1/2 − √(k1² − 4k2)/2 and obtains the second root by Vieta, which is
    free of cancellation for k1 ≥ 0. For k1 < 0 the roots are the negatives of those of
    s² − k1 s + k2; a complex pair is returned exactly conjugate; for k1 = k2 = 0 both are 0.

    Parameters
    ----------
    k1, k2 : array_like
        Gains in 1/s and 1/s².

    Returns
    -------
    ndarray of complex, shape ``broadcast(k1, k2).shape + (2,)``
        Pole 0 is the faster real pole (or the one with negative imaginary part), pole 1 the
        other, in rad/s.
    """
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    with np.errstate(all="ignore"):
        poles = bridge.observer_poles(np.abs(k1), k2)
    poles = np.where((k1 < 0.0)[..., None], -poles, poles)
    # Real coefficients: a complex pair is exactly conjugate (Vieta's division is not).
    complex_pair = (poles[..., 0].imag != 0.0)[..., None]
    poles = np.where(complex_pair, np.stack([poles[..., 0], poles[..., 0].conj()], -1), poles)
    return np.where(((k1 == 0.0) & (k2 == 0.0))[..., None], 0.0 + 0.0j, poles)


def stability_class(k1: ArrayLike, k2: ArrayLike) -> NDArray[np.str_]:
    """Classify the per-axis error dynamics: ``"stable"``, ``"marginal"`` or ``"unstable"``.

    Stable iff k1 > 0 and k2 > 0 (Routh–Hurwitz). Marginal when the largest real part is
    exactly 0: k1 = 0 with k2 ≥ 0 (poles ±j√k2) or k2 = 0 with k1 ≥ 0 (poles 0 and −k1).
    """
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    marginal = ((k1 == 0.0) & (k2 >= 0.0)) | ((k2 == 0.0) & (k1 >= 0.0))
    stable = (k1 > 0.0) & (k2 > 0.0)
    return np.where(stable, "stable", np.where(marginal, "marginal", "unstable"))


def _positive_root(linear: FloatArray, constant: FloatArray) -> FloatArray:
    """The positive root of y² + p y + q = 0 with q < 0, in the cancellation-free form."""
    discriminant = np.sqrt(linear * linear - 4.0 * constant)
    with np.errstate(all="ignore"):
        return np.where(
            linear > 0.0, -2.0 * constant / (linear + discriminant), (discriminant - linear) / 2.0
        )


def lowpass_bandwidth(c1: ArrayLike, c0: ArrayLike) -> FloatArray:
    """−3 dB bandwidth of c0/(s² + c1 s + c0) in rad/s, through the bridge's closed form.

    d → d̂ = k2/(s² + k1 s + k2) has exactly this form, and so has the normalised
    backstepping loop e → z1 ∝ 1/(s² + α2 s + α1(α2 − α1)); both use the positive root of
    u² + (c1² − 2c0) u − (10^0.3 − 1) c0² = 0, u = ω² (derived in ``symbolic.observer``).

    Parameters
    ----------
    c1, c0 : array_like
        Denominator coefficients in 1/s and 1/s².

    Returns
    -------
    ndarray
        Bandwidth in rad/s; NaN unless c1 > 0 and c0 > 0.
    """
    c1, c0 = np.broadcast_arrays(np.asarray(c1, dtype=float), np.asarray(c0, dtype=float))
    with np.errstate(all="ignore"):
        values = bridge.observer_bandwidth(c1, c0)
    return np.where((c1 > 0.0) & (c0 > 0.0), values, np.nan)


def rejection_bandwidth(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Disturbance-rejection bandwidth: where |e/d| = |s(s + k1)/(s² + k1 s + k2)| crosses −3 dB.

    |e/d|² rises from 0 at ω = 0 to 1 as ω → ∞. With y = ω²/k2 and c = 10^(−3/10),
    |e/d|² = c ⇔ (1 − c) y² + (4ζ²(1 − c) + 2c) y − c = 0, whose roots have product
    −c/(1 − c) < 0: exactly one is positive, so the crossing is unique and from below.

    Parameters
    ----------
    k1, k2 : array_like
        Gains in 1/s and 1/s².

    Returns
    -------
    ndarray
        ω in rad/s; NaN unless k1 > 0 and k2 > 0.
    """
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    c = BANDWIDTH_LEVEL
    stable = (k1 > 0.0) & (k2 > 0.0)
    with np.errstate(all="ignore"):
        omega_n = np.sqrt(np.where(stable, k2, np.nan))
        damping_squared = (k1 / (2.0 * omega_n)) ** 2
        linear = (4.0 * damping_squared * (1.0 - c) + 2.0 * c) / (1.0 - c)
        y = _positive_root(linear, np.full_like(linear, -c / (1.0 - c)))
        return np.where(stable, omega_n * np.sqrt(y), np.nan)


def _peak_time_factor(damping: FloatArray) -> FloatArray:
    """f(ζ) = arccos ζ/√(1 − ζ²) (ζ < 1), arccosh ζ/√(ζ² − 1) (ζ > 1), analytic at ζ = 1.

    Near ζ = 1, with δ = 1 − ζ, f = 1 + δ/3 + 2δ²/15 + O(δ³) (θ/sin θ with cos θ = ζ).
    """
    delta = 1.0 - damping
    near = np.abs(delta) < 1e-4
    with np.errstate(all="ignore"):
        product = np.abs(delta * (1.0 + damping))
        under = np.arccos(np.clip(damping, -1.0, 1.0)) / np.sqrt(product)
        over = np.arccosh(np.maximum(damping, 1.0)) / np.sqrt(product)
    series = 1.0 + delta / 3.0 + 2.0 * delta * delta / 15.0
    return np.where(near, series, np.where(damping < 1.0, under, over))


def dhat_peaking(k1: ArrayLike, k2: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Peak of |d̂(t)| per unit initial rate error η(0) = ω(0) − ω̂(0), and its time.

    With e(0) = 0 and d ≡ 0, d̂(t) = k2 g(t) η(0), g the impulse response of
    1/(s² + k1 s + k2). Its global extremum is the first one, at t* = f(ζ)/ωn with
    f(ζ) = arccos ζ/√(1 − ζ²) (analytically continued past ζ = 1), where
    max |d̂|/|η(0)| = ωn exp(−ζ f(ζ)) (ωn/e at ζ = 1; → k2/k1 for ζ ≫ 1).

    Parameters
    ----------
    k1, k2 : array_like
        Gains in 1/s and 1/s².

    Returns
    -------
    peak : ndarray
        max |d̂| per unit |η(0)|, in 1/s (rad/s² per rad/s).
    time : ndarray
        Time of the peak in s. Both NaN unless k1 > 0 and k2 > 0.
    """
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    stable = (k1 > 0.0) & (k2 > 0.0)
    with np.errstate(all="ignore"):
        omega_n = np.sqrt(np.where(stable, k2, np.nan))
        damping = k1 / (2.0 * omega_n)
        factor = _peak_time_factor(damping)
        return omega_n * np.exp(-damping * factor), factor / omega_n


def _safeguarded_newton(
    function: Callable[[FloatArray, NDArray[np.intp]], tuple[FloatArray, FloatArray]],
    start: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    *,
    tolerance: float = 1e-13,
    iterations: int = 60,
) -> FloatArray:
    """Vectorised Newton's method kept inside [lower, upper] by bisection (f(lower) ≥ 0 ≥ f(upper)).

    ``function(x, index)`` returns (f, f′) at the points ``index`` for a decreasing f. A step
    that leaves the bracket or is not finite is replaced by the bracket midpoint. A point is
    done when |f| ≤ ``tolerance`` (f is a log-ratio here, so this is a relative accuracy of
    the response level) or its step is below 4 ulp.
    """
    x = np.clip(start, lower, upper)
    lower, upper = lower.copy(), upper.copy()
    active = np.ones(x.shape, dtype=bool)
    for _ in range(iterations):
        index = np.flatnonzero(active)
        if index.size == 0:
            break
        point = x[index]
        with np.errstate(all="ignore"):
            value, slope = function(point, index)
            low = np.where(value > 0.0, point, lower[index])
            high = np.where(value < 0.0, point, upper[index])
            candidate = point - value / slope
        bad = ~np.isfinite(candidate) | (candidate <= low) | (candidate >= high)
        candidate = np.where(bad, 0.5 * (low + high), candidate)
        done = (np.abs(value) <= tolerance) | (
            np.abs(candidate - point) <= 4.0 * np.finfo(float).eps * np.abs(point)
        )
        lower[index], upper[index] = low, high
        x[index] = np.where(np.abs(value) <= tolerance, point, candidate)
        active[index[done]] = False
    return x


def settling_time(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """Exact 2 % settling time of the observer error after a step in d, vectorised.

    Definition: for d a unit step (d̂(0) = 0, η(0) = 0), e = d − d̂ starts at 1 and decays;
    t_s is the last time |e(t)| = 0.02, so |e| ≤ 2 % of the step for all t ≥ t_s. This is the
    ``SettlingTime`` of python-control's ``step_info`` for d → d̂ with threshold 0.02.

    e(t) = L⁻¹{(s + k1)/(s² + k1 s + k2)} and ė = −k2 g(t) (g as in :func:`dhat_peaking`):

    - ζ < 1, with cos χ = ζ, σ = k1/2, ω_d = ωn sin χ: e(t) = e^{−σt} sin(ω_d t + χ)/sin χ.
      Its extrema are at ω_d t = nπ with |e| = e^{−nπ cot χ}; the last crossing lies in
      the lobe n* = ⌈ln 50 · tan χ/π⌉ − 1, at phase θ = ω_d t − n*π ∈ (0, π − χ), where
      ln|e| − ln 0.02 is decreasing and concave in θ.
    - ζ ≥ 1, with slow and fast poles −a, −b and κ = (b − a)/a:
      e = e^{−u}(1 + (1 − e^{−κu})/κ), u = a t (at ζ = 1, (1 + u)e^{−u}); the root lies in
      u ∈ [ln 50, u_c] with (1 + u_c)e^{−u_c} = 0.02, u_c = −1 − W₋₁(−0.02/e) ≈ 5.834.

    Both roots are found by a bracketed Newton iteration on ln|e| − ln 0.02. For very light
    damping the crossing sits near a lobe's peak, where t_s is ill-conditioned in ζ itself.

    Parameters
    ----------
    k1, k2 : array_like
        Gains in 1/s and 1/s².

    Returns
    -------
    ndarray
        t_s in s; NaN unless k1 > 0 and k2 > 0.
    """
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    result = np.full(k1.shape, np.nan)
    stable = (k1 > 0.0) & (k2 > 0.0)
    omega_n = np.sqrt(np.where(stable, k2, 1.0))
    damping = np.where(stable, k1, 2.0) / (2.0 * omega_n)
    under = stable & (damping < 1.0)
    over = stable & ~under

    if np.any(under):
        chi = np.arccos(damping[under])
        cot_chi = 1.0 / np.tan(chi)
        lobe = np.maximum(np.ceil(_LOG_THRESHOLD / (np.pi * cot_chi)) - 1.0, 0.0)
        offset = -np.log(np.sin(chi)) - cot_chi * lobe * np.pi + _LOG_THRESHOLD

        def lobe_equation(theta: FloatArray, at: NDArray) -> tuple[FloatArray, FloatArray]:
            value = np.log(np.sin(theta + chi[at])) - cot_chi[at] * theta + offset[at]
            slope = 1.0 / np.tan(theta + chi[at]) - cot_chi[at]
            return value, slope

        upper = np.pi - chi
        envelope = np.tan(chi) * (_LOG_THRESHOLD - np.log(np.sin(chi))) - lobe * np.pi
        theta = _safeguarded_newton(lobe_equation, np.minimum(envelope, upper), 0.0 * chi, upper)
        result[under] = (lobe * np.pi + theta) / (omega_n[under] * np.sin(chi))

    if np.any(over):
        zeta, frequency = damping[over], omega_n[over]
        nu = frequency * np.sqrt((zeta - 1.0) * (zeta + 1.0))
        slow = k2[over] / (zeta * frequency + nu)
        ratio = 2.0 * nu / slow

        def overdamped_equation(u: FloatArray, at: NDArray) -> tuple[FloatArray, FloatArray]:
            kappa = ratio[at]
            with np.errstate(all="ignore"):
                rise = np.where(kappa > 0.0, -np.expm1(-kappa * u) / kappa, u)
            value = -u + np.log1p(rise) + _LOG_THRESHOLD
            slope = -1.0 + np.exp(-kappa * u) / (1.0 + rise)
            return value, slope

        lower_u = np.full(slow.shape, _LOG_THRESHOLD)
        upper_u = np.full(slow.shape, _CRITICAL_SETTLING)
        u = _safeguarded_newton(overdamped_equation, upper_u, lower_u, upper_u)
        result[over] = u / slow
    return result


@dataclass(frozen=True)
class GainMetrics(Serialisable):
    """Every closed-form observer metric over an array of gains (read-only arrays, one shape).

    Attributes
    ----------
    k1, k2 : ndarray
        Gains in 1/s and 1/s².
    poles : ndarray of complex, shape ``k1.shape + (2,)``
        Roots of s² + k1 s + k2 in rad/s (see :func:`observer_poles` for the order).
    stable : ndarray of bool
        k1 > 0 and k2 > 0.
    natural_frequency : ndarray
        ωn = √k2 in rad/s (NaN for k2 < 0).
    damping_ratio : ndarray
        ζ = k1/(2√k2) (NaN for k2 ≤ 0).
    bandwidth : ndarray
        −3 dB bandwidth of d → d̂ in rad/s.
    rejection_bandwidth : ndarray
        Where |e/d| crosses −3 dB from below, rad/s.
    ramp_error : ndarray
        Steady |e| per unit ramp slope, k1/k2, in s.
    noise_peak_gain, noise_peak_frequency : ndarray
        max |n → d̂| = k2/k1 in 1/s, at ω = √k2 in rad/s.
    noise_variance : ndarray
        Variance of d̂ per unit intensity of white rate noise, k2²/(2k1), in 1/s³ (the
        closed-form solution of the 2×2 Lyapunov equation).
    peak_gain_zeta_to_e : ndarray
        ‖h‖₁ of ζ → e in s: exact worst-case |e| per unit bound on |ḋ|.
    settling_time : ndarray
        2 % settling time of e after a step in d, s (:func:`settling_time`).
    dhat_peaking, dhat_peaking_time : ndarray
        max |d̂| per unit initial rate error in 1/s, and when, s (:func:`dhat_peaking`).
    euler_stability_limit : ndarray
        Largest stable forward-Euler sample period in s; 0 where no period is stable.

    Every other entry except the poles, ωn and ζ is NaN where ``stable`` is False.
    """

    k1: NDArray[np.float64]
    k2: NDArray[np.float64]
    poles: NDArray[np.complex128]
    stable: NDArray[np.bool_]
    natural_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    bandwidth: NDArray[np.float64]
    rejection_bandwidth: NDArray[np.float64]
    ramp_error: NDArray[np.float64]
    noise_peak_gain: NDArray[np.float64]
    noise_peak_frequency: NDArray[np.float64]
    noise_variance: NDArray[np.float64]
    peak_gain_zeta_to_e: NDArray[np.float64]
    settling_time: NDArray[np.float64]
    dhat_peaking: NDArray[np.float64]
    dhat_peaking_time: NDArray[np.float64]
    euler_stability_limit: NDArray[np.float64]

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the gain arrays."""
        return self.k1.shape

    @staticmethod
    def units() -> dict[str, str]:
        """Unit of each real-valued metric, by attribute name (from the one table of units,
        :data:`pidob_design.design.requirements.METRIC_UNITS`)."""
        return {
            item.name: METRIC_UNITS[item.name]
            for item in fields(GainMetrics)
            if item.name in METRIC_UNITS and item.name != "poles"
        }

    def scalar_names(self) -> tuple[str, ...]:
        """Names of the real-valued per-point arrays (everything but ``poles``)."""
        return tuple(item.name for item in fields(self) if item.name != "poles")

    def columns(self) -> list[tuple[str, NDArray]]:
        """Flat (name, values) columns, one entry per point: gains, pole parts, every metric."""
        poles = self.poles.reshape(-1, 2)
        columns: list[tuple[str, NDArray]] = [
            ("k1", self.k1.reshape(-1)),
            ("k2", self.k2.reshape(-1)),
            ("pole0_re", poles[:, 0].real),
            ("pole0_im", poles[:, 0].imag),
            ("pole1_re", poles[:, 1].real),
            ("pole1_im", poles[:, 1].imag),
        ]
        columns += [
            (name, getattr(self, name).reshape(-1))
            for name in self.scalar_names()
            if name not in ("k1", "k2")
        ]
        return columns


def evaluate_gains(k1: ArrayLike, k2: ArrayLike) -> GainMetrics:
    """Evaluate every observer metric on arrays of gains (broadcast together).

    Parameters
    ----------
    k1, k2 : array_like
        Gains in 1/s and 1/s²; any real values (unstable ones give NaN metrics).

    Returns
    -------
    GainMetrics

    Examples
    --------
    >>> metrics = evaluate_gains(10.0, 100.0)
    >>> round(float(metrics.bandwidth), 4), round(float(metrics.peak_gain_zeta_to_e), 4)
    (12.7119, 0.1713)
    """
    k1, k2 = np.broadcast_arrays(np.asarray(k1, dtype=float), np.asarray(k2, dtype=float))
    stable = (k1 > 0.0) & (k2 > 0.0)
    poles = observer_poles(k1, k2)
    with np.errstate(all="ignore"):
        natural_frequency = np.where(k2 >= 0.0, bridge.observer_natural_frequency(k1, k2), np.nan)
        damping_ratio = np.where(k2 > 0.0, bridge.observer_damping_ratio(k1, k2), np.nan)
        noise_frequency, noise_gain = bridge.observer_noise_peak(k1, k2)
        ramp = bridge.observer_ramp_error(k1, k2)
        l1_norm = zeta_to_error_l1_norm(k1, k2)
        variance = k2 * k2 / (2.0 * k1)
    peak, peak_time = dhat_peaking(k1, k2)

    def masked(values: ArrayLike) -> NDArray[np.float64]:
        return _readonly(np.where(stable, values, np.nan))

    return GainMetrics(
        k1=_readonly(k1),
        k2=_readonly(k2),
        poles=_readonly(poles, complex),
        stable=_readonly(stable, bool),
        natural_frequency=_readonly(natural_frequency),
        damping_ratio=_readonly(damping_ratio),
        bandwidth=masked(lowpass_bandwidth(k1, k2)),
        rejection_bandwidth=masked(rejection_bandwidth(k1, k2)),
        ramp_error=masked(ramp),
        noise_peak_gain=masked(noise_gain),
        noise_peak_frequency=masked(noise_frequency),
        noise_variance=masked(variance),
        peak_gain_zeta_to_e=masked(l1_norm),
        settling_time=masked(settling_time(k1, k2)),
        dhat_peaking=masked(peak),
        dhat_peaking_time=masked(peak_time),
        euler_stability_limit=_readonly(euler_stability_limit(poles)),
    )
