"""Stability margins of one axis's loop broken at the torque input.

Gain margin, phase margin and the crossover frequencies are python-control's
:func:`control.stability_margins` of the loop transfer L (so a gain margin below 1 is a
gain-reduction margin: the loop goes unstable when its gain is *lowered* by that factor),
without the phase crossovers that do not cross (:func:`stability_margins`).
The delay margin is the smallest φᵢ/ωᵢ over every gain crossover ωᵢ (|L(jωᵢ)| = 1) with phase
margin φᵢ wrapped into [0, 2π): the pure delay that first puts a closed-loop pole on the
stability boundary. The sensitivity peak Ms = max |1/(1 + L)| and the complementary peak
Mt = max |L/(1 + L)| are located on a logarithmic frequency grid and refined by a bounded
scalar search; for a sampled loop the frequencies run up to the Nyquist frequency π/T.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pidob_design.lazy import lazy_import

__all__ = [
    "LoopMargins",
    "frequency_grid",
    "frequency_values",
    "loop_margins",
    "peak_magnitude",
    "stability_margins",
]

control = lazy_import("control")
scipy_optimize = lazy_import("scipy.optimize")

Array = NDArray[np.float64]

_GRID_POINTS = 2000


@dataclass(frozen=True)
class LoopMargins:
    """Classical margins of one loop.

    Attributes
    ----------
    gain_margin : float
        As :func:`control.stability_margins` returns it (inf when the phase never crosses
        −180°), dimensionless.
    phase_margin : float
        In degrees (inf when |L| never crosses 1).
    phase_crossover_frequency : float
        Frequency of the gain margin, rad/s (nan when none).
    crossover_frequency : float
        Gain-crossover frequency of the phase margin, rad/s (nan when none).
    delay_margin : float
        Smallest pure delay that destabilises the loop, s (inf when |L| never crosses 1).
    sensitivity_peak : float
        Ms = max |S(jω)|, S = 1/(1 + L), dimensionless.
    sensitivity_peak_frequency : float
        Where Ms is reached, rad/s.
    complementary_peak : float
        Mt = max |T(jω)|, T = L/(1 + L), dimensionless.
    complementary_peak_frequency : float
        Where Mt is reached, rad/s.
    """

    gain_margin: float
    phase_margin: float
    phase_crossover_frequency: float
    crossover_frequency: float
    delay_margin: float
    sensitivity_peak: float
    sensitivity_peak_frequency: float
    complementary_peak: float
    complementary_peak_frequency: float


def frequency_grid(system: control.StateSpace, points: int = _GRID_POINTS) -> Array:
    """Logarithmic grid from 10⁻³ × the slowest to 10³ × the fastest pole or zero, rad/s.

    For a sampled system (``system.dt`` = T > 0) the grid stops just below π/T.
    """
    sampled = bool(system.dt)
    poles = np.asarray(system.poles(), dtype=complex)
    zeros = np.asarray(system.zeros(), dtype=complex)
    roots = np.concatenate((poles, zeros))
    if sampled:
        roots = np.log(roots[np.abs(roots) > 1e-12].astype(complex)) / system.dt
    sizes = np.abs(roots)
    sizes = sizes[(sizes > 1e-9) & np.isfinite(sizes)]
    low = 1e-3 * (sizes.min() if sizes.size else 1.0)
    high = 1e3 * (sizes.max() if sizes.size else 1.0)
    if sampled:
        high = min(high, math.pi / system.dt * (1.0 - 1e-9))
        low = min(low, high * 1e-6)
    return np.logspace(math.log10(low), math.log10(high), points)


def frequency_values(system: control.StateSpace, frequencies: Array) -> NDArray[np.complex128]:
    """G(jω) (or G(e^{jωT}) when sampled) of a SISO state-space system, by linear solves."""
    frequencies = np.asarray(frequencies, dtype=float)
    points = 1j * frequencies
    if system.dt:
        points = np.exp(points * system.dt)
    size = system.A.shape[0]
    shifted = points[:, None, None] * np.eye(size) - system.A[None, :, :]
    right = np.broadcast_to(system.B[:, :1], (points.size, size, 1))
    states = np.linalg.solve(shifted, right)[..., 0]
    return states @ system.C[0] + system.D[0, 0]


def peak_magnitude(
    system: control.StateSpace, frequencies: Array | None = None
) -> tuple[float, float]:
    """Return (max |G(jω)|, argmax ω in rad/s) of a SISO system, grid then bounded refinement.

    Parameters
    ----------
    system : control.StateSpace
        SISO, continuous or sampled.
    frequencies : ndarray, optional
        Grid in rad/s; default :func:`frequency_grid`.
    """
    grid = frequency_grid(system) if frequencies is None else np.asarray(frequencies, dtype=float)
    magnitude = np.abs(frequency_values(system, grid))
    index = int(np.argmax(magnitude))
    low = grid[max(index - 1, 0)]
    high = grid[min(index + 1, grid.size - 1)]
    if high <= low:
        return float(magnitude[index]), float(grid[index])

    def negative(log_frequency: float) -> float:
        return -float(np.abs(frequency_values(system, np.array([math.exp(log_frequency)]))[0]))

    search = scipy_optimize.minimize_scalar(
        negative,
        bounds=(math.log(low), math.log(high)),
        method="bounded",
        options={"xatol": 1e-10},
    )
    if -search.fun > magnitude[index]:
        return float(-search.fun), float(math.exp(search.x))
    return float(magnitude[index]), float(grid[index])


def _refined_roots(function, grid: Array, values: Array, candidates: Array) -> list[float]:
    """Roots of ``function`` (of log ω) from sign changes of ``values`` on ``grid`` and near
    ``candidates``, each refined by brentq."""
    logs = np.log(grid)
    brackets = [
        (logs[index], logs[index + 1])
        for index in np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]
    ]
    for candidate in np.atleast_1d(candidates):
        if np.isfinite(candidate) and candidate > 0.0:
            centre = math.log(float(candidate))
            brackets.append((centre - 0.05, centre + 0.05))
    roots: list[float] = []
    for low, high in brackets:
        try:
            f_low, f_high = function(low), function(high)
        except np.linalg.LinAlgError:
            continue
        if not (np.isfinite(f_low) and np.isfinite(f_high)) or f_low * f_high > 0.0:
            continue
        root = math.exp(scipy_optimize.brentq(function, low, high, xtol=1e-14, rtol=1e-13))
        if not any(math.isclose(root, known, rel_tol=1e-8) for known in roots):
            roots.append(root)
    return sorted(roots)


def stability_margins(loop: control.StateSpace, returnall: bool = False) -> tuple:
    """Gain and phase margins with python-control's conventions, crossovers located robustly.

    Returns what :func:`control.stability_margins` returns (gm, pm, sm, wpc, wgc, wms; all
    crossings with ``returnall``), with the same selection rule (the gain margin closest to 1
    in log terms, the phase margin smallest in magnitude). The crossovers are the sign changes
    of Im L (with Re L < 0) and of log |L| on :func:`frequency_grid`, together with
    python-control's polynomial-method candidates, each refined by brentq on L itself:
    python-control's polynomials are ill-conditioned for high-order sampled loops and can
    report crossings where |L| is far from 1, or a "phase crossover" where L only approaches
    the negative real axis as ω → 0.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Falling back to 'frd' method.*")
        _, _, stability, candidates_phase, candidates_gain, stability_frequencies = (
            control.stability_margins(loop, returnall=True)
        )
    grid = frequency_grid(loop)
    response = frequency_values(loop, grid)

    def imaginary(log_frequency: float) -> float:
        return float(frequency_values(loop, np.array([math.exp(log_frequency)]))[0].imag)

    def log_gain(log_frequency: float) -> float:
        value = frequency_values(loop, np.array([math.exp(log_frequency)]))[0]
        return float(np.log(abs(value))) if value != 0 else -math.inf

    phase_frequencies = np.array(
        [
            value
            for value in _refined_roots(imaginary, grid, response.imag, candidates_phase)
            if frequency_values(loop, np.array([value]))[0].real < 0.0
        ]
    )
    with np.errstate(divide="ignore"):
        grid_gain = np.log(np.abs(response))
    crossovers = np.array(_refined_roots(log_gain, grid, grid_gain, candidates_gain))
    at_phase = frequency_values(loop, phase_frequencies) if phase_frequencies.size else np.array([])
    gains = 1.0 / np.abs(at_phase) if phase_frequencies.size else np.array([])
    at_gain = frequency_values(loop, crossovers) if crossovers.size else np.array([])
    phases = (
        np.remainder(np.angle(at_gain, deg=True), 360.0) - 180.0 if crossovers.size else at_gain
    )
    if returnall:
        return gains, phases, stability, phase_frequencies, crossovers, stability_frequencies
    gain, phase_frequency = math.inf, math.nan
    finite = np.isfinite(gains) & (gains > 0)
    if finite.any():
        index = int(
            np.argmin(np.where(finite, np.abs(np.log(np.where(finite, gains, 1.0))), np.inf))
        )
        gain, phase_frequency = float(gains[index]), float(phase_frequencies[index])
    phase, crossover = math.inf, math.nan
    if phases.size:
        index = int(np.argmin(np.abs(phases)))
        phase, crossover = float(phases[index]), float(crossovers[index])
    stability = np.atleast_1d(stability)
    smallest = float(np.min(stability)) if stability.size else math.inf
    frequency = (
        float(np.atleast_1d(stability_frequencies)[int(np.argmin(stability))])
        if stability.size
        else math.nan
    )
    return gain, phase, smallest, phase_frequency, crossover, frequency


def _delay_margin(loop: control.StateSpace) -> float:
    """min φᵢ/ωᵢ over all gain crossovers, φᵢ wrapped into [0, 2π); inf when there is none."""
    margins = stability_margins(loop, returnall=True)
    phase_margins, crossovers = np.atleast_1d(margins[1]), np.atleast_1d(margins[4])
    best = math.inf
    for phase, frequency in zip(phase_margins, crossovers, strict=True):
        if not (np.isfinite(phase) and np.isfinite(frequency)) or frequency <= 0.0:
            continue
        wrapped = math.radians(float(phase)) % (2.0 * math.pi)
        best = min(best, wrapped / float(frequency))
    return best


def loop_margins(loop: control.StateSpace) -> LoopMargins:
    """Margins, delay margin and sensitivity peaks of a SISO loop transfer L.

    Parameters
    ----------
    loop : control.StateSpace
        L, with the loop closed by unit negative feedback (``control.feedback(L, 1)``).

    Returns
    -------
    LoopMargins
    """
    gain, phase, _, phase_frequency, crossover, _ = stability_margins(loop)
    one = control.ss([], [], [], [[1.0]], loop.dt)
    sensitivity = control.feedback(one, loop)
    complementary = control.feedback(loop, one)
    grid = frequency_grid(loop)
    sensitivity_peak, sensitivity_frequency = peak_magnitude(sensitivity, grid)
    complementary_peak, complementary_frequency = peak_magnitude(complementary, grid)
    return LoopMargins(
        gain_margin=float(gain),
        phase_margin=float(phase),
        phase_crossover_frequency=float(phase_frequency),
        crossover_frequency=float(crossover),
        delay_margin=_delay_margin(loop),
        sensitivity_peak=sensitivity_peak,
        sensitivity_peak_frequency=sensitivity_frequency,
        complementary_peak=complementary_peak,
        complementary_peak_frequency=complementary_frequency,
    )
