"""Simulation engine vs python-control and scipy, on the same closed-loop model.

1. One 10 s run of the paper scenario: the engine's fixed-step RK4 (h = 1e-3 s, the design's
   step) against ``control.input_output_response`` and ``solve_ivp`` (RK45, default
   tolerances), each one's largest attitude deviation from a DOP853 reference (rtol 1e-10).
2. Monte Carlo, 1000 samples x 10 s, ε ~ U(−0.2, 0.2): the batched engine against a loop of
   ``solve_ivp`` RK45 per sample, at equal accuracy (largest attitude deviation ≤ 1e-6 rad from
   DOP853). The engine uses the largest step of a short list that meets 1e-6 rad on a check
   subset; the baseline the loosest rtol that does. The loop is timed on a subset of samples
   and its cost per sample extrapolated. Target: ≥ 50x cheaper per sample.

Two baselines share the same model: (a) ``solve_ivp`` on the engine's own right-hand side for
one sample (:meth:`ClosedLoopModel.ode_function`), (b) a hand-written scalar right-hand side
in plain Python floats (the paper scenario only), so that the ratio is not an artefact of numpy
overhead on three-element arrays.
"""

from __future__ import annotations

import math
import time

import control
import numpy as np
from scipy.integrate import solve_ivp

from pidob_design.design import load_design
from pidob_design.sim import closed_loop_initial_state, closed_loop_iosys, simulate_batch
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.sampling import draw_samples

SAMPLES = 1000
LOOP_SAMPLES = 5
CHECK_SAMPLES = 5
ACCURACY = 1e-6
ENGINE_STEPS = (0.025, 0.02, 0.01, 0.005, 0.001)
BASELINE_RTOLS = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7)


def _best_time(function, repeats: int = 3) -> tuple[float, object]:
    """CPU time of this process (best of ``repeats``): steadier than wall time on a shared box."""
    best, value = math.inf, None
    for _ in range(repeats):
        start = time.process_time()
        value = function()
        best = min(best, time.process_time() - start)
    return best, value


def _scalar_paper_rhs(epsilon: np.ndarray):
    """Paper kinematics, eq. 15, composite constant law (eqs. 11–13), eq. 3, in floats."""
    ixx, iyy, izz = 0.177, 0.177, 0.334
    jx, jy, jz = (value * (1 + e) for value, e in zip((ixx, iyy, izz), epsilon, strict=True))
    a1, a2, a3, a4, a5, a6 = 5.0, 8.0, 5.0, 8.0, 4.0, 6.0
    k1, k2 = 10.0, 100.0
    sin = math.sin

    def rhs(t, x):
        phi, theta, psi, p, q, r, ph, qh, rh, dx, dy, dz = x
        z1, z3, z5 = -phi, -theta, -psi
        z2, z4, z6 = a1 * z1 - p, a3 * z3 - q, a5 * z5 - r
        tx = (izz - iyy) * q * r + ixx * (a2 * z2 - a1 * a1 * z1 - dx)
        ty = (ixx - izz) * p * r + iyy * (a4 * z4 - a3 * a3 * z3 - dy)
        tz = (iyy - ixx) * p * q + izz * (a6 * z6 - a5 * a5 * z5 - dz)
        tilt = phi + theta
        d1 = 0.5 + sin(tilt) + 0.2 * sin(t)
        d2 = 0.5 + sin(tilt / 2) + 0.2 * sin(2 * t)
        d3 = 0.25
        pd = (iyy - izz) * q * r / ixx + tx / ixx + d1
        qd = (izz - ixx) * p * r / iyy + ty / iyy + d2
        rd = (ixx - iyy) * p * q / izz + tz / izz + d3
        ex, ey, ez = p - ph, q - qh, r - rh
        return [
            p, q, r, pd, qd, rd,
            (jy - jz) * q * r / jx + tx / jx + k1 * ex + dx,
            (jz - jx) * p * r / jy + ty / jy + k1 * ey + dy,
            (jx - jy) * p * q / jz + tz / jz + k1 * ez + dz,
            k2 * ex, k2 * ey, k2 * ez,
        ]  # fmt: skip

    return rhs


def _reference(model: ClosedLoopModel, times: np.ndarray) -> np.ndarray:
    solution = solve_ivp(
        model.ode_function(), (0.0, times[-1]), model.initial_state()[0], method="DOP853",
        rtol=1e-10, atol=1e-12, t_eval=times,
    )  # fmt: skip
    return solution.y[0:3].T


def single_run() -> None:
    design = load_design("paper")
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)))
    engine_time, batch = _best_time(
        lambda: simulate_batch(design, np.zeros((1, 3)), record=("attitude",), record_every=1)
    )
    times = batch.time
    reference = _reference(model, times)
    system = closed_loop_iosys(design)
    initial = closed_loop_initial_state(design)
    iosys_time, response = _best_time(
        lambda: control.input_output_response(system, times, 0.0, initial), repeats=2
    )
    scipy_time, solution = _best_time(
        lambda: solve_ivp(model.ode_function(), (0.0, 10.0), initial, method="RK45", t_eval=times)
    )
    coarse = load_design("paper", ["simulation.step=0.04"])
    coarse_time, coarse_batch = _best_time(
        lambda: simulate_batch(coarse, np.zeros((1, 3)), record=("attitude",), record_every=1)
    )
    coarse_reference = _reference(model, coarse_batch.time)
    rows = [
        ("engine RK4 h=1e-3", engine_time, np.abs(batch.traces["attitude"][0] - reference).max()),
        ("engine RK4 h=0.04", coarse_time,
         np.abs(coarse_batch.traces["attitude"][0] - coarse_reference).max()),
        ("control.input_output_response", iosys_time,
         np.abs(response.outputs[0:3].T - reference).max()),
        ("solve_ivp RK45 default tol", scipy_time, np.abs(solution.y[0:3].T - reference).max()),
    ]  # fmt: skip
    print("single 10 s paper run (CPU s, best of repeats; accuracy vs DOP853 at rtol 1e-10)")
    for name, elapsed, error in rows:
        print(f"  {name:32s} {elapsed * 1e3:9.1f} ms   max |Δ attitude| {error:.2e} rad")
    print(
        f"  ratios to the engine at h=1e-3: input_output_response {iosys_time / engine_time:.2f}x,"
        f" solve_ivp RK45 {scipy_time / engine_time:.2f}x; at comparable accuracy (h=0.04): "
        f"input_output_response {iosys_time / coarse_time:.1f}x, "
        f"solve_ivp RK45 {scipy_time / coarse_time:.2f}x"
    )


def _engine_step(design_overrides: list[str], epsilon: np.ndarray, references) -> float:
    for step in ENGINE_STEPS:
        design = load_design("paper", [*design_overrides, f"simulation.step={step}"])
        batch = simulate_batch(design, epsilon, record=("attitude",), record_every=1)
        error = max(
            np.abs(batch.traces["attitude"][index] - references[index](batch.time)).max()
            for index in range(epsilon.shape[0])
        )
        if error <= ACCURACY:
            return step, error
    raise RuntimeError("no engine step meets the accuracy")


def montecarlo() -> None:
    design = load_design("paper")
    drawn = draw_samples(2024, 0, SAMPLES, epsilon=design.mismatch.interval)
    check = np.asarray(drawn.epsilon[:CHECK_SAMPLES])
    dense = []
    for row in check:
        model = ClosedLoopModel(design, "composite", row[None, :])
        solution = solve_ivp(
            model.ode_function(), (0.0, 10.0), model.initial_state()[0], method="DOP853",
            rtol=1e-10, atol=1e-12, dense_output=True,
        )  # fmt: skip
        dense.append(lambda t, s=solution: s.sol(t)[0:3].T)
    step, engine_error = _engine_step([], check, dense)
    stepped = load_design("paper", [f"simulation.step={step}"])
    engine_time, _ = _best_time(
        lambda: simulate_batch(stepped, np.asarray(drawn.epsilon), record=()), repeats=2
    )
    default_time, _ = _best_time(
        lambda: simulate_batch(design, np.asarray(drawn.epsilon), record=()), repeats=1
    )
    grid = np.linspace(0.0, 10.0, 1001)
    print(f"Monte Carlo {SAMPLES} x 10 s, ε ~ U(−0.2, 0.2), equal accuracy ≤ {ACCURACY:g} rad")
    print(
        f"  engine, one batched RK4, h = {step:g} s: {engine_time:.2f} s "
        f"({engine_time / SAMPLES * 1e3:.3f} ms/sample), max |Δ| {engine_error:.2e} rad; "
        f"at the design step 1e-3 s: {default_time:.2f} s"
    )
    for label, make in (
        ("solve_ivp RK45 on the engine RHS", lambda row: ClosedLoopModel(
            design, "composite", row[None, :]).ode_function()),
        ("solve_ivp RK45 on a scalar float RHS", _scalar_paper_rhs),
    ):  # fmt: skip
        initial = closed_loop_initial_state(design)
        chosen = None
        for rtol in BASELINE_RTOLS:
            error = max(
                np.abs(
                    solve_ivp(make(row), (0, 10), initial, method="RK45", rtol=rtol, t_eval=grid)
                    .y[0:3]
                    .T
                    - dense[index](grid)
                ).max()
                for index, row in enumerate(check)
            )
            if error <= ACCURACY:
                chosen = (rtol, error)
                break
        rtol, error = chosen
        subset = np.asarray(drawn.epsilon[:LOOP_SAMPLES])

        def loop(rows=subset, rtol=rtol, make=make, initial=initial) -> None:
            for row in rows:
                solve_ivp(make(row), (0, 10), initial, method="RK45", rtol=rtol, t_eval=grid)

        loop_time, _ = _best_time(loop, repeats=2)
        per_sample = loop_time / LOOP_SAMPLES
        print(
            f"  {label:38s} rtol {rtol:g} (max |Δ| {error:.2e} rad): "
            f"{per_sample * 1e3:.2f} ms/sample, {per_sample * SAMPLES:.1f} s extrapolated; "
            f"ratio per sample {per_sample / (engine_time / SAMPLES):.0f}x"
        )


def main() -> None:
    """Run both comparisons and print times, ratios and accuracies."""
    single_run()
    montecarlo()


if __name__ == "__main__":
    main()
