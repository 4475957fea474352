"""Backstepping bounds and the switching law's region of attraction (docs/theory.md §8, §9).

References: the closed forms 1/(α1(α2 − α1)) and 1/(α2 − α1) (docs/theory.md §8, 1/15 for roll);
python-control ``lyap``; exact piecewise-constant simulation of ż = A_z z + B_z e with
scipy.linalg.expm; scipy.integrate.solve_ivp (rtol 1e-10) of ż2 = α1 z2 − β g(z2/w) − e from
just inside and just outside the region of attraction; the fixed point of the saturated law
under a constant e, z2* = −b_e w/(β − α1 w), derived by hand in this comment.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from pidob_design.lti.controller_bounds import controller_error_bounds
from pidob_design.lti.switching import boundary_layer_bounds, switching_analysis
from pidob_design.symbolic.bridge import backstepping_error_matrices, switching_attraction_radius

ALPHAS = {"roll-pitch": (5.0, 8.0), "yaw": (4.0, 6.0), "repeated": (3.0, 6.0), "wide": (1.0, 9.0)}
ERROR_BOUND = 0.3769  # rad/s²: about the paper's roll b_e = 2.2 · 0.1713


def test_roll_attitude_bound_is_one_fifteenth_of_b_e() -> None:
    bounds = controller_error_bounds(5.0, 8.0, ERROR_BOUND)
    assert bounds.exact.attitude == pytest.approx(ERROR_BOUND / 15.0, rel=1e-14, abs=0)
    assert bounds.exact.z2 == pytest.approx(ERROR_BOUND / 3.0, rel=1e-14, abs=0)
    assert bounds.attitude_bound == bounds.exact.attitude


@pytest.mark.parametrize("alphas", ALPHAS.values(), ids=ALPHAS.keys())
def test_controller_bounds_ordered_and_lyapunov_checked(alphas: tuple[float, float]) -> None:
    bounds = controller_error_bounds(*alphas, ERROR_BOUND)
    assert bounds.stable
    A, B = backstepping_error_matrices(*alphas)
    P = control.lyap(A.T, np.eye(2))
    condition = np.linalg.cond(P)
    reference = 2 * np.linalg.norm(P @ B) * np.sqrt(condition)
    assert bounds.lyapunov.state_gain == pytest.approx(reference, rel=1e-9, abs=0)
    for field in ("attitude", "z2", "state_norm"):
        exact = getattr(bounds.exact, field)
        assert (
            getattr(bounds.lyapunov, field)
            >= getattr(bounds.ellipsoid, field)
            >= exact * (1 - 1e-12)
        )


@pytest.mark.parametrize("alphas", ALPHAS.values(), ids=ALPHAS.keys())
def test_worst_and_random_estimation_errors_respect_the_bounds(alphas: tuple[float, float]) -> None:
    bounds = controller_error_bounds(*alphas, ERROR_BOUND)
    A, B = backstepping_error_matrices(*alphas)
    B = B.reshape(-1)
    inverse_B = np.linalg.solve(A, B)
    step = scipy.linalg.expm(A * 0.01)
    # the e → z1 impulse response has one sign: the worst case is a constant e = ±b_e
    state = np.zeros(2)
    for _ in range(4000):
        state = step @ (state + inverse_B * ERROR_BOUND) - inverse_B * ERROR_BOUND
    assert abs(state[0]) >= 0.99 * bounds.exact.attitude
    assert abs(state[0]) == pytest.approx(bounds.exact.attitude, rel=1e-9, abs=0)
    rng = np.random.default_rng(int(100 * alphas[0] + alphas[1]))
    levels = ERROR_BOUND * rng.choice([-1.0, 1.0], 3000)
    state, peak_z1, peak_z2 = np.zeros(2), 0.0, 0.0
    for level in np.repeat(levels, rng.integers(1, 40, levels.size))[:20_000]:
        state = step @ (state + inverse_B * level) - inverse_B * level
        peak_z1, peak_z2 = max(peak_z1, abs(state[0])), max(peak_z2, abs(state[1]))
    assert peak_z1 <= bounds.exact.attitude
    assert peak_z2 <= bounds.exact.z2


@pytest.mark.parametrize(
    "alphas", [(5.0, 5.0), (5.0, 4.0), (-1.0, 3.0)], ids=["equal", "below", "neg"]
)
def test_unstable_gains_are_flagged_with_finite_output(alphas: tuple[float, float]) -> None:
    bounds = controller_error_bounds(*alphas, ERROR_BOUND)
    assert not bounds.stable
    data = bounds.to_dict()
    assert data["attitude_bound"] is None and data["exact"]["z1"] is None
    assert "unstable" in bounds.notes[0]


def test_paper_initial_state_lies_outside_the_region_of_attraction() -> None:
    # docs/theory.md §9: z2(0) = α1 z1(0) − x2(0) = 5·(−0.5) − 0.5 = −3 with β1 = 1.
    analysis = switching_analysis(5.0, 1.0, ERROR_BOUND, z2_initial=-3.0)
    assert analysis.roa_z2 == pytest.approx((1.0 - ERROR_BOUND) / 5.0, rel=1e-14, abs=0)
    assert analysis.roa_z2 == pytest.approx(
        float(switching_attraction_radius(5.0, 1.0, ERROR_BOUND)), rel=1e-14, abs=0
    )
    assert analysis.beta_margin == pytest.approx(1.0 - ERROR_BOUND, rel=1e-14, abs=0)
    assert not analysis.initial_state_inside
    assert analysis.diverges
    assert analysis.to_dict()["initial_state_inside"] is False


def _simulate_sign_law(z2_initial, alpha, beta, error, horizon=20.0):
    """ż2 = α1 z2 − β sign(z2) − e(z2); stops when z2 reaches 0 or grows past 50·|z2(0)|."""

    def reached_zero(_t, z):
        return z[0]

    def escaped(_t, z):
        return abs(z[0]) - 50.0 * abs(z2_initial)

    reached_zero.terminal = escaped.terminal = True
    return solve_ivp(
        lambda _t, z: [alpha * z[0] - beta * np.sign(z[0]) - error(z[0])],
        (0.0, horizon),
        [z2_initial],
        events=(reached_zero, escaped),
        rtol=1e-10,
        atol=1e-12,
    )


@pytest.mark.parametrize("side", [0.98, 1.02], ids=["inside", "outside"])
def test_sign_law_converges_inside_and_diverges_outside(side: float) -> None:
    alpha, beta = 5.0, 1.0
    analysis = switching_analysis(alpha, beta, ERROR_BOUND, z2_initial=-side * 0.1246)
    start = -side * analysis.roa_z2

    def adversarial(z2: float) -> float:  # e = −b_e sign(z2) pushes |z2| outwards
        return -ERROR_BOUND * np.sign(z2)

    solution = _simulate_sign_law(start, alpha, beta, adversarial)
    if side < 1:
        assert solution.t_events[0].size == 1  # reached z2 = 0 (then slides)
    else:
        assert solution.t_events[1].size == 1  # escaped
    # from beyond (β + b_e)/α1 it diverges even with the most helpful e
    beyond = -1.02 * analysis.divergence_radius
    helpful = _simulate_sign_law(beyond, alpha, beta, lambda z2: ERROR_BOUND * np.sign(z2))
    assert helpful.t_events[1].size == 1


@pytest.mark.parametrize("variant", ["saturation", "boundary-layer"])
def test_boundary_layer_ultimate_bound_is_reached_and_never_exceeded(variant: str) -> None:
    alpha, beta, width = 5.0, 1.0, 0.05
    ultimate, attraction = boundary_layer_bounds(alpha, beta, ERROR_BOUND, width, variant)
    if variant == "saturation":
        # inside the layer: ż2 = −(β/w − α1) z2 − e, fixed point b_e w/(β − α1 w)
        assert float(ultimate) == pytest.approx(
            ERROR_BOUND * width / (beta - alpha * width), rel=1e-14
        )
        assert float(attraction) == pytest.approx((beta - ERROR_BOUND) / alpha, rel=1e-14)

    def law(z2: float) -> float:
        ratio = z2 / width
        return float(np.clip(ratio, -1, 1) if variant == "saturation" else np.tanh(ratio))

    def settle(z2_initial: float, error) -> np.ndarray:
        solution = solve_ivp(
            lambda t, z: [alpha * z[0] - beta * law(z[0]) - error(t)],
            (0.0, 8.0),
            [z2_initial],
            rtol=1e-11,
            atol=1e-13,
            max_step=0.02,
        )
        return solution.y[0]

    constant = settle(0.95 * float(attraction), lambda _t: ERROR_BOUND)
    assert abs(constant[-1]) == pytest.approx(float(ultimate), rel=1e-6)
    rng = np.random.default_rng(3)
    levels = ERROR_BOUND * rng.uniform(-1, 1, 400)
    random = settle(-0.9 * float(attraction), lambda t: levels[int(t * 13) % levels.size])
    assert np.max(np.abs(random[len(random) // 2 :])) <= float(ultimate) * (1 + 1e-9)
    outside = settle(1.05 * float(attraction), lambda _t: -ERROR_BOUND)
    assert abs(outside[-1]) > 10 * float(attraction)


def test_layer_bounds_shrink_with_width_and_vanish_when_too_wide() -> None:
    widths = np.array([0.0, 0.01, 0.05, 0.1, 0.124, 0.2])
    ultimate, attraction = boundary_layer_bounds(5.0, 1.0, ERROR_BOUND, widths, "saturation")
    assert ultimate[0] == 0.0  # pure sign law: ideal sliding
    assert np.all(np.diff(ultimate[:5]) > 0)
    assert np.isnan(ultimate[-1]) and np.isnan(attraction[-1])  # w > (β − b_e)/α1
    tanh_ultimate, _ = boundary_layer_bounds(5.0, 1.0, ERROR_BOUND, widths[1:4], "boundary-layer")
    assert np.all(tanh_ultimate[:2] >= ultimate[1:3])  # tanh(x) ≤ x: tanh is less stiff
    assert np.isnan(tanh_ultimate[2])  # max of β tanh(r/w) − α1 r is below b_e at w = 0.1
    analysis = switching_analysis(
        5.0, 1.0, ERROR_BOUND, z2_initial=0.05, variant="saturation", width=0.05
    )
    assert analysis.initial_state_inside
    assert analysis.ultimate_z1 == pytest.approx(float(ultimate[2]) / 5.0, rel=1e-14)
    with pytest.raises(ValueError, match="unknown layer variant"):
        boundary_layer_bounds(5.0, 1.0, ERROR_BOUND, 0.1, "sign")
