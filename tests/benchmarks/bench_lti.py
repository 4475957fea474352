"""Vectorised observer sweep vs a python-control loop (``control.poles`` + ``control.bandwidth``).

Both evaluate the same gains: the high-gain law k1 = 10ρ, k2 = 100ρ² over ρ ∈ [0.1, 100]
(ζ = 0.5 throughout, so the poles are well conditioned for python-control's ``np.roots``).
The loop is timed on an evenly spaced subset and its cost per point extrapolated; the
vectorised engine computes every metric (poles, ωn, ζ, bandwidths, ramp error, noise peak and
variance, ‖h‖₁, settling time, d̂ peaking, Euler limit) for 10⁵ points. Targets:
≥ 1000× cheaper per point, agreement ≤ 1e-9 relative.
"""

from __future__ import annotations

import time

import control
import numpy as np

from pidob_design.lti.sweep import rho_sweep

POINTS = 100_000
LOOP_POINTS = 300


def _best_time(function, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    """Time both, print the per-point ratio and the largest relative differences."""
    rho = np.geomspace(0.1, 100.0, POINTS)
    rho_sweep("high-gain", rho[:10], 10.0, 100.0)  # build the lambdified bridge once
    vector_time = _best_time(lambda: rho_sweep("high-gain", rho, 10.0, 100.0))
    sweep = rho_sweep("high-gain", rho, 10.0, 100.0)

    subset = np.linspace(0, POINTS - 1, LOOP_POINTS).round().astype(int)
    k1, k2 = sweep.metrics.k1[subset], sweep.metrics.k2[subset]
    start = time.perf_counter()
    reference_poles, reference_bandwidth = [], []
    for gain_1, gain_2 in zip(k1, k2, strict=True):
        system = control.tf([gain_2], [1.0, gain_1, gain_2])
        reference_poles.append(control.poles(system))
        reference_bandwidth.append(control.bandwidth(system))
    loop_time = time.perf_counter() - start

    per_point_vector = vector_time / POINTS
    per_point_loop = loop_time / LOOP_POINTS
    bandwidth_difference = np.max(
        np.abs(sweep.metrics.bandwidth[subset] - reference_bandwidth)
        / np.asarray(reference_bandwidth)
    )
    pole_difference = 0.0
    for ours, theirs in zip(sweep.metrics.poles[subset], reference_poles, strict=True):
        for pole in theirs:  # order-insensitive matching
            pole_difference = max(pole_difference, np.min(np.abs(ours - pole)) / abs(pole))

    print(f"   vectorised sweep, every metric, {POINTS} points: {vector_time * 1e3:.1f} ms "
          f"({per_point_vector * 1e9:.0f} ns/point)")  # fmt: skip
    print(f"   python-control loop (poles + bandwidth), {LOOP_POINTS} points: {loop_time:.2f} s "
          f"({per_point_loop * 1e6:.0f} µs/point)")  # fmt: skip
    print(f"   ratio per point: {per_point_loop / per_point_vector:,.0f}x (target >= 1000x)")
    print(f"   largest relative difference: bandwidth {bandwidth_difference:.1e}, "
          f"poles {pole_difference:.1e} (target <= 1e-9)")  # fmt: skip


if __name__ == "__main__":
    main()
