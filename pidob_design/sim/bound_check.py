"""Closed-loop check of the bounds: simulated peaks against guaranteed bounds (docs/theory.md §7.5).

:func:`validate_bounds` simulates the design's scenario (nominal Ĵ = J, and optionally with
the design's inertia mismatch) and compares, per axis:

- the late estimation error |e| with the exact, invariant-ellipsoid and Lyapunov bounds of
  :func:`~pidob_design.lti.bounds.compute_bounds` (docs/theory.md §7);
- the late attitude error |z1| with the cascade bound b_e‖e → z1‖₁, ‖e → z1‖₁ =
  1/(α1(α2 − α1)) (docs/theory.md §8);
- the rate ζ of the lumped disturbance measured along the run by finite differences
  (labelled ``empirical``), the a-priori bζ it should respect, and the bounds recomputed
  with it;
- a late-time cascade figure, from the rate measured for t ≥ transient and the simulated
  state at the transient, set against the simulated steady attitude error (docs/theory.md
  §8: read with the late rate, the cascade bound |φ| ≤ b_e/15 comes within a factor of about
  2 of the simulated late error).

The bounds are ultimate (t → ∞). At a finite time T the error also holds what is left of the
response to the initial state, so every comparison adds the *transient tail*: the peak over
t ≥ T of the free response of the linear cascade (η, e, z1, z2), exact for the constant law
with paper kinematics and Ĵ = J in the controller. Up to that tail the split is exact:

    z1(t) = free response + (ζ → z1) * ζ − (e → z1) * m,    m = lumped disturbance − d,

since the observer error e_obs = lumped − d̂ obeys the observer error dynamics driven by ζ,
while the attitude is driven by the true error d − d̂ = e_obs − m (the controller uses J).
Without mismatch m = 0. With mismatch m contains (J⁻¹ − Ĵ⁻¹)τ and ζ contains τ̇: neither has
an a-priori bound, so the mismatch run reports only empirical figures, labelled so. An
empirical bound is a number measured on one trajectory, never a guarantee.

The late-time figure takes the maxima of ζ and m over t ≥ T only, so it must restart the
cascade at T (docs/theory.md (7.8)): for t ≥ T the split above holds with the free response
of the *simulated* state x(T) = (η, e, z1, z2)(T), which holds the cascade's memory of the
inputs before T (the free response of x(0) alone misses it; on the paper's mismatch run the
yaw error at T is still decaying from that memory and would exceed the figure).

Comparisons with an a-priori bound whose assumptions hold (``guaranteed``) and with the
envelope it rests on (``assumption``) are pass/fail. Comparisons with an ``estimate`` or an
``empirical`` figure decide nothing: they are *not applicable* (informational), and whether
the simulated peak lies within the figure is recorded beside the verdict
(:attr:`~pidob_design.sim.bound_check_results.BoundComparison.within`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design
from pidob_design.errors import UsageError
from pidob_design.lti.assumptions import run_broken_assumptions
from pidob_design.lti.bounds import BoundsReport, compute_bounds
from pidob_design.lti.peak_gain import (
    backstepping_l1_norm,
    free_response_peak,
    zeta_to_error_l1_norm,
)
from pidob_design.sim.bound_check_results import (
    ABSOLUTE_TOLERANCE,
    RELATIVE_TOLERANCE,
    AxisBoundCheck,
    BoundComparison,
    BoundValidation,
    ScenarioBoundCheck,
    compare_to_bound,
)
from pidob_design.sim.engine import simulate
from pidob_design.sim.results import SimulationResult
from pidob_design.symbolic.bridge import backstepping_error_matrices, observer_error_matrices

__all__ = [
    "ABSOLUTE_TOLERANCE",
    "RELATIVE_TOLERANCE",
    "AxisBoundCheck",
    "BoundComparison",
    "BoundValidation",
    "ScenarioBoundCheck",
    "validate_bounds",
]

Array = NDArray[np.float64]

_NO_A_PRIORI = (
    "with Ĵ ≠ J the lumped disturbance (d + model error) has no a-priori bound: its rate "
    "contains τ̇ and its model error (J⁻¹ − Ĵ⁻¹)τ; only empirical figures are given"
)
_STATE_ROWS = {"error": np.array([0.0, 1.0, 0.0, 0.0]), "z1": np.array([0.0, 0.0, 1.0, 0.0])}


def _late_max(time: Array, values: Array, start: float) -> Array:
    """max |values| per axis over t ≥ start (NaN where the window is empty)."""
    mask = time >= start
    if not mask.any():
        return np.full(values.shape[1], np.nan)
    return np.abs(values[mask]).max(axis=0)


def _cascade_matrix(design: Design, axis: int) -> Array:
    """State matrix of (η, e, z1, z2) for one axis, constant law: ż2 = … − e (docs/theory.md §8)."""
    observer, _ = observer_error_matrices(design.observer.k1[axis], design.observer.k2[axis])
    controller, input_column = backstepping_error_matrices(*design.controller.axis_gains(axis))
    matrix = np.zeros((4, 4))
    matrix[0:2, 0:2] = observer
    matrix[2:4, 2:4] = controller
    matrix[2:4, 1] = np.asarray(input_column, dtype=float).reshape(2)
    return matrix


def _tail(matrix: Array, initial: Array, start: float, row: Array) -> float:
    """Peak over t ≥ start of |row · e^{A t} x(0)|: what is left of the initial response."""
    if not np.all(np.isfinite(initial)) or not np.isfinite(start):
        return float("nan")
    shifted = scipy.linalg.expm(matrix * start) @ initial
    return float(free_response_peak(matrix, shifted, row[: matrix.shape[0]]))


def _rate_signal(design: Design, result: SimulationResult) -> tuple[Array, Array | None]:
    """Return (signal whose rate is ζ, model error m = lumped − d, or None where m is absent).

    The lumped disturbance differs from d only through the observer's inertia mismatch ε or a
    motor lag unknown to it. Without either it equals d up to rounding (which grows with the
    gyroscopic and torque terms): d itself is then differentiated (ζ = ḋ) and m is zero.
    """
    rotor = design.vehicle.rotor
    lag = rotor is not None and rotor.motor_time_constant > 0
    if not (lag or np.any(np.asarray(result.epsilon) != 0.0)):
        return result.disturbance, None
    return result.lumped_disturbance, result.lumped_disturbance - result.disturbance


def _finite_difference_rate(time: Array, signal: Array) -> Array:
    if time.size < 3:
        return np.full_like(signal, np.nan)
    return np.gradient(signal, time, axis=0, edge_order=2)


def _scenario_notes(design: Design, result: SimulationResult) -> list[str]:
    simulation, notes = design.simulation, []
    if result.diverged:
        notes.append(
            f"the run diverged at t = {result.diverged_at:.4g} s ({result.divergence_reason}); "
            "its late peaks are missing or meaningless and the checks fail"
        )
    if simulation.noise.gyro or simulation.noise.attitude:
        notes.append("sensor noise drives the observer error too; the bounds do not cover it")
    if simulation.sample_rate is not None:
        notes.append(
            f"sampled controller at {simulation.sample_rate:g} Hz: the bounds and the cascade "
            "tail are those of the continuous-time loop; with Ĵ ≠ J the lumped disturbance "
            "jumps at every tick and its finite-difference rate reflects the jumps"
        )
    if simulation.kinematics == "full":
        notes.append(
            "full ZYX kinematics: e enters the Euler-angle error through the kinematic matrix; "
            "the linear cascade (and its tail) is exact for paper kinematics only"
        )
    rotor = design.vehicle.rotor
    if rotor is not None and rotor.motor_time_constant > 0:
        notes.append("the motor lag is unknown to the observer and enters its lumped disturbance")
    if design.controller.law != "constant":
        notes.append(
            "switching law: no linear cascade e → z1, so no transient tail and no late-time "
            "cascade figure; the attitude is compared with the bounds layer's switching bound"
        )
    return notes


def _a_priori_statement(
    report: BoundsReport, mismatch: bool, model_error: bool
) -> tuple[bool, str]:
    if mismatch:
        return False, _NO_A_PRIORI
    if model_error:
        return False, (
            "the lumped disturbance differs from d (e.g. a motor lag unknown to the observer): "
            "its rate has no a-priori bound; only empirical figures are given"
        )
    sources = sorted({item.observer.rate.source for item in report.axes})
    if "unavailable" in sources:
        return False, "Ĵ = J, but no a-priori bound on ζ = ḋ exists for at least one axis"
    rate = report.rate
    text = f"Ĵ = J: a-priori bounds apply (bζ source: {', '.join(sources)}"
    if any(source in ("model", "estimate") for source in sources):
        text += (
            f"; over the envelope |φ|, |θ|, |ψ| ≤ {rate.envelope_attitude:g} rad, "
            f"|p|, |q|, |r| ≤ {rate.envelope_rate:g} rad/s"
        )
    return True, text + ")"


def _envelope_checks(report: BoundsReport, result: SimulationResult) -> list[BoundComparison]:
    if not any(item.observer.rate.source in ("model", "estimate") for item in report.axes):
        return []
    rate = report.rate
    detail = "the a-priori bζ is derived for states inside this envelope only"
    return [
        compare_to_bound(
            "simulated max |φ|, |θ|, |ψ| inside the bζ envelope",
            "all",
            float(np.nanmax(np.abs(result.attitude))),
            rate.envelope_attitude,
            "assumption",
            "rad",
            detail,
        ),
        compare_to_bound(
            "simulated max |p|, |q|, |r| inside the bζ envelope",
            "all",
            float(np.nanmax(np.abs(result.rates))),
            rate.envelope_rate,
            "assumption",
            "rad/s",
            detail,
        ),
    ]


@dataclass(frozen=True)
class _MeasuredRun:
    """What one simulated run gives the checks, arrays of shape (points, 3) or (3,)."""

    time: Array
    initial: Array  # (3, 4): (η, e, z1, z2) at t = 0 per axis
    late_state: Array  # (3, 4): (η, e, z1, z2) at the first sample t ≥ transient per axis
    observer_error: Array  # lumped − d̂
    true_error: Array  # late max |d − d̂|
    attitude: Array  # late max |z1|
    rate_all: Array
    rate_late: Array
    model_all: Array
    model_late: Array
    has_model_error: bool


def _measure(design: Design, result: SimulationResult) -> tuple[_MeasuredRun, str]:
    """Return the measured figures of ``result`` and how its empirical rate was obtained."""
    time, transient = result.time, float(design.simulation.transient)
    signal, model_error = _rate_signal(design, result)
    has_model_error = model_error is not None
    if model_error is None:
        model_error = np.zeros_like(signal)
    rate = _finite_difference_rate(time, signal)
    observer_error = result.estimation_error
    if has_model_error:
        observer_error = result.lumped_disturbance - result.disturbance_estimate
    states = np.stack(
        [
            result.rates - result.rate_estimate,
            observer_error,
            result.attitude_error,
            result.rate_tracking_error,
        ],
        axis=-1,
    )
    late = np.flatnonzero(time >= transient)
    measured = _MeasuredRun(
        time=time,
        initial=states[0],
        late_state=states[late[0]] if late.size else np.full_like(states[0], np.nan),
        observer_error=observer_error,
        true_error=_late_max(time, result.estimation_error, transient),
        attitude=_late_max(time, result.attitude_error, transient),
        rate_all=np.nanmax(np.abs(rate), axis=0),
        rate_late=_late_max(time, rate, transient),
        model_all=np.nanmax(np.abs(model_error), axis=0),
        model_late=_late_max(time, model_error, transient),
        has_model_error=has_model_error,
    )
    what = (
        "d/dt of the lumped disturbance (d + model error, with τ̇ terms)"
        if has_model_error
        else "ζ = ḋ (the lumped disturbance equals d)"
    )
    step = float(time[1] - time[0]) if time.size > 1 else float("nan")
    epsilon = [round(float(value), 6) for value in result.epsilon]
    method = (
        f"closed-loop run with ε = {epsilon}: max over the run of |{what}| by second-order "
        f"central differences of the {time.size}-point trace (step {step:g} s)"
    )
    return measured, method


def _axis_check(
    design: Design, axis: int, report: BoundsReport, a_priori: bool, run: _MeasuredRun
) -> AxisBoundCheck:
    name, nan = AXES[axis], float("nan")
    transient = float(design.simulation.transient)
    prior, measured = report.axes[axis], report.empirical[axis]  # type: ignore[index]
    settling = (prior if a_priori else measured).observer.settling_time
    inside = np.isfinite(settling) and settling < float(design.simulation.duration)
    start = float(settling) if inside else transient
    constant = design.controller.law == "constant"
    matrix, initial = _cascade_matrix(design, axis), run.initial[axis]
    error_tail = _tail(matrix[0:2, 0:2], initial[0:2], start, _STATE_ROWS["error"])
    attitude_tail = _tail(matrix, initial, transient, _STATE_ROWS["z1"]) if constant else nan
    error_gain = float(zeta_to_error_l1_norm(design.observer.k1[axis], design.observer.k2[axis]))
    cascade_gain = float(backstepping_l1_norm(*design.controller.axis_gains(axis)))
    cascade_gain = cascade_gain if constant else nan
    error = _late_max(run.time, run.observer_error[:, axis : axis + 1], start)[0]
    attitude, rate_all, rate_late = run.attitude[axis], run.rate_all[axis], run.rate_late[axis]
    model_all, model_late = run.model_all[axis], run.model_late[axis]
    if constant:
        empirical_attitude = measured.attitude_bound + model_all * cascade_gain
    else:
        empirical_attitude = measured.attitude_bound if model_all == 0.0 else nan
    window_tail = _tail(matrix, run.late_state[axis], 0.0, _STATE_ROWS["z1"]) if constant else nan
    late_time = (error_gain * rate_late + model_late) * cascade_gain + window_tail
    tail_z1 = attitude_tail if constant else 0.0
    tail_text = (
        f"+ transient tail {attitude_tail:.3g} rad (free response of (η, e, z1, z2), "
        f"t ≥ {transient:g} s)"
        if constant
        else "no transient tail (switching law)"
    )
    error_text = f"+ transient tail {error_tail:.3g} rad/s² (free response, t ≥ {start:.4g} s)"
    items: list[BoundComparison] = []

    def add(label: str, simulated: float, bound: float, kind: str, unit: str, how: str) -> None:
        items.append(compare_to_bound(f"{name}: {label}", name, simulated, bound, kind, unit, how))

    observer = prior.observer
    if a_priori:
        kind = "guaranteed" if observer.guaranteed else "estimate"
        rate_text = f"bζ = {observer.rate.value:g} rad/s³ ({observer.rate.source})"
        for label, method in (
            ("exact", observer.exact),
            ("ellipsoid", observer.ellipsoid),
            ("Lyapunov", observer.lyapunov),
        ):
            how = f"{label} bound {method.error:.4g} rad/s² with {rate_text} {error_text}"
            add(f"late |e| ≤ {label} bound", error, method.error + error_tail, kind, "rad/s²", how)
        how = f"finite-difference rate of the simulated disturbance against {rate_text}"
        add(
            "max |ζ| along the run ≤ a-priori bζ",
            rate_all,
            observer.rate.value,
            kind,
            "rad/s³",
            how,
        )
        how = f"{prior.attitude_bound_method}: {prior.attitude_bound:.4g} rad {tail_text}"
        add(
            "late |z1| ≤ cascade attitude bound",
            attitude,
            prior.attitude_bound + tail_z1,
            "guaranteed" if prior.guaranteed else "estimate",
            "rad",
            how,
        )
    how = f"‖h‖₁·max|ζ| = {error_gain:.4g} s × {rate_all:.4g} rad/s³ {error_text}"
    bound = measured.observer.exact.error + error_tail
    add("late |e| ≤ exact bound with the empirical rate", error, bound, "empirical", "rad/s²", how)
    if np.isfinite(empirical_attitude):
        how = (
            "(‖h‖₁·max|ζ| + max|m|)·‖e → z1‖₁ over the whole run, m = lumped − d "
            f"(max|m| = {model_all:.3g} rad/s²) {tail_text}"
        )
        bound = empirical_attitude + tail_z1
        add(
            "late |z1| ≤ cascade bound with the empirical rate",
            attitude,
            bound,
            "empirical",
            "rad",
            how,
        )
    if constant:
        how = (
            f"(‖h‖₁·max|ζ| + max|m|)·‖e → z1‖₁ with maxima over t ≥ {transient:g} s "
            f"(max|ζ| = {rate_late:.4g} rad/s³, max|m| = {model_late:.3g} rad/s²) + free "
            f"response {window_tail:.3g} rad of the simulated (η, e, z1, z2) at t = "
            f"{transient:g} s (the cascade's memory of earlier inputs)"
        )
        add("late |z1| ≤ late-time cascade bound", attitude, late_time, "empirical", "rad", how)
    return AxisBoundCheck(
        axis=name,
        estimation_start=start,
        simulated_late_error=float(error),
        simulated_late_true_error=float(run.true_error[axis]),
        simulated_late_attitude_error=float(attitude),
        a_priori_rate=float(observer.rate.value) if a_priori else nan,
        empirical_rate=float(rate_all),
        empirical_late_rate=float(rate_late),
        model_error=float(model_all),
        late_model_error=float(model_late),
        error_tail=error_tail,
        attitude_tail=float(attitude_tail),
        late_window_tail=float(window_tail),
        exact_error_bound=float(observer.exact.error) if a_priori else nan,
        ellipsoid_error_bound=float(observer.ellipsoid.error) if a_priori else nan,
        lyapunov_error_bound=float(observer.lyapunov.error) if a_priori else nan,
        attitude_bound=float(prior.attitude_bound) if a_priori else nan,
        empirical_error_bound=float(measured.observer.exact.error),
        empirical_attitude_bound=float(empirical_attitude),
        late_time_attitude_bound=float(late_time),
        observed_error_attitude_bound=float(run.true_error[axis] * cascade_gain),
        comparisons=tuple(items),
    )


def _observed_assumptions(report: BoundsReport, result: SimulationResult) -> tuple[str, ...]:
    """Assumptions of the bounds ``result`` was seen to break: a rotor at its speed limit, the
    state leaving the bζ envelope (when bζ rests on it)."""
    sources = {item.source for item in report.rate.axes}
    saturated = result.metrics.time_saturated
    with np.errstate(invalid="ignore"):
        attitude = float(np.nanmax(np.abs(result.attitude))) if result.attitude.size else 0.0
        rates = float(np.nanmax(np.abs(result.rates))) if result.rates.size else 0.0
    return run_broken_assumptions(
        max_abs_attitude=attitude,
        max_abs_rate=rates,
        envelope_attitude=report.rate.envelope_attitude,
        envelope_rate=report.rate.envelope_rate,
        envelope_matters=bool(sources & {"model", "estimate"}),
        time_saturated=() if saturated is None else np.asarray(saturated).tolist(),
    )


def _scenario_check(design: Design, result: SimulationResult, scenario: str) -> ScenarioBoundCheck:
    run, method = _measure(design, result)
    method = f"{scenario} {method}"
    options = {"empirical_rate": run.rate_all, "empirical_method": method}
    report = compute_bounds(design, epsilon=result.epsilon, **options)
    observed = _observed_assumptions(report, result)
    if observed:  # what the run broke turns the affected bounds into estimates
        report = compute_bounds(design, epsilon=result.epsilon, observed=observed, **options)
    mismatch = bool(np.any(np.asarray(result.epsilon) != 0.0))
    a_priori, statement = _a_priori_statement(report, mismatch, run.has_model_error)
    axes = tuple(_axis_check(design, axis, report, a_priori, run) for axis in range(3))
    return ScenarioBoundCheck(
        scenario=scenario,
        epsilon=tuple(float(value) for value in result.epsilon),  # type: ignore[arg-type]
        a_priori_bound=a_priori,
        a_priori_statement=statement,
        attitude_start=float(design.simulation.transient),
        rate_method=method,
        bounds=report,
        axes=axes,  # type: ignore[arg-type]
        envelope=tuple(_envelope_checks(report, result)) if a_priori else (),
        diverged=bool(result.diverged),
        notes=tuple(_scenario_notes(design, result)),
        observed_assumptions=observed,
        simulation=result,
    )


def validate_bounds(
    design: Design,
    *,
    epsilon: ArrayLike | str | None = None,
    nominal: SimulationResult | None = None,
) -> BoundValidation:
    """Simulate the design and set the simulated peaks against its bounds, per axis.

    Parameters
    ----------
    design : Design
        The design; its scenario is ``design.simulation`` (paper section IV.C for the
        ``paper`` preset), simulated with the composite controller (observer estimate).
    epsilon : None, "design", float or array_like of 3
        ``None``: the nominal run only (Ĵ = J). Otherwise also a run with this observer
        mismatch ε (eq. 16); ``"design"`` is the design's "with mismatch" ε
        (:func:`~pidob_design.sim.engine.mismatch_epsilon`).
    nominal : SimulationResult, optional
        The design's nominal composite run (Ĵ = J), when the caller already has it; it is
        simulated here otherwise.

    Returns
    -------
    BoundValidation
        ``nominal`` scenario first, then ``mismatch``. Each comparison has its margin and is
        labelled ``guaranteed`` or ``assumption`` (pass/fail), or ``estimate`` or
        ``empirical`` (informational: not applicable, with ``within`` saying whether the
        simulated peak lies within the figure). With mismatch no a-priori bound exists; only
        empirical figures are given.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> check = validate_bounds(load_design("paper"))
    >>> roll = check.scenario("nominal").axis("roll")
    >>> bool(roll.simulated_late_attitude_error <= roll.attitude_bound)
    True
    """
    runs = []
    if epsilon is not None:  # first, so that a bad ε is reported before the nominal run
        runs.append(("mismatch", simulate(design, epsilon=epsilon, baseline=False)))
    if nominal is None:
        nominal = simulate(design, epsilon=None, baseline=False)
    elif nominal.controller != "composite" or np.any(np.asarray(nominal.epsilon) != 0.0):
        raise UsageError("nominal: expected the composite run with Ĵ = J (epsilon = 0)")
    runs.insert(0, ("nominal", nominal))
    scenarios = tuple(_scenario_check(design, result, name) for name, result in runs)
    notes = (
        "bounds are ultimate (t → ∞); at a finite time each comparison adds the transient "
        "tail, the peak over the late window of the free response of the linear cascade "
        "(η, e, z1, z2) from the simulated initial state",
        f"a comparison passes when simulated ≤ bound·(1 + {RELATIVE_TOLERANCE:g}) + "
        f"{ABSOLUTE_TOLERANCE:g} (integration error of RK4 at the design step)",
        "comparisons with an estimate or an empirical figure are informational (not "
        "applicable): such a figure can be exceeded, so it decides no verdict",
        "the attitude is driven by d − d̂ = (lumped − d̂) − m with m = lumped − d, because the "
        "controller uses the true J: the cascade input bound is ‖h‖₁·max|ζ| + max|m|, and the "
        "empirical attitude_bound of compute_bounds alone (which omits m) is no attitude bound "
        "under mismatch",
        "empirical figures (rates, their bounds, the late-time cascade) are measured on one "
        "trajectory and are not guarantees",
        "late-time cascade: maxima over t ≥ transient, restarted from the simulated state at "
        "the transient (its free response holds the memory of earlier inputs); the cascade bound "
        "|z1| ≤ b_e/(α1(α2 − α1)) read with b_e = the simulated late |d − d̂| is reported as "
        "observed_error_attitude_bound",
    )
    return BoundValidation(design.name, scenarios, notes)
