"""The linearised closed loop of one axis: plant, motor lag, ZOH, delay, observer and law.

The loop is the simulator's (:mod:`pidob_design.sim.closedloop`) linearised about the set-point
(zero rates, zero attitude error), where the gyroscopic terms of paper eq. 1 vanish to first
order and every axis decouples (docs/theory.md §1, §8). Per axis, with x the attitude error
(measured from the target), w the body rate, J the true inertia and Ĵ = J(1 + ε) the observer's
(paper eq. 16):

- plant: ẋ = w, ẇ = τₐ/J + d;
- motor lag (time constant T_m > 0): τ̇ₐ = (u − τₐ)/T_m; without it τₐ = u;
- law (paper eq. 11, constant α): u = J(−α1(α2 − α1) x − α2 w − d̂), with the true J;
- observer (paper eq. 3): ω̂̇ = u/Ĵ + k1 (w − ω̂) + d̂, d̂̇ = k2 (w − ω̂). It is told the
  commanded torque u; the lag is not known to it.

With a sample period T the law and observer tick as in the simulator: at tₖ the law reads xₖ,
wₖ and d̂ₖ and gives uₖ; the observer advances by its exact ZOH update with wₖ and uₖ held; the
plant integrates uₖ held over [tₖ, tₖ₊₁). A computation delay D (sampled loops only) delays the
torque reaching the plant by D: over each period the plant sees the torque of the tick
⌊D/T⌋ + 1 before for the first frac(D/T)·T and of the tick ⌊D/T⌋ before for the rest.

The loop is broken at the torque input (between the law's output u and the actuator):
:meth:`AxisLoop.open_loop` maps the torque entering the actuator to the law's output, and the
loop transfer is L = −(that map), so that closing with unit negative feedback (python-control's
``feedback(L, 1)``) gives the loop. With L affine in 1/Ĵ, the closed-loop state matrix is
A(μ) = A₀ + μ A₁ with μ = 1/(1 + ε), which the exact ε-interval computation uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from pidob_design.lti.loop_margins import StateSpace

__all__ = ["AxisLoop", "LoopMatrices", "zoh_input_matrix"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class _Held:
    transition: Array
    integral: Array


_SERIES_TERMS = 20


def _phi_functions(argument: float) -> tuple[float, float, float]:
    """(φ₁, φ₂, φ₃)(z), φₖ(z) = Σₙ zⁿ/(n + k)!, so that φ₁ = (eᶻ − 1)/z and φₖ₊₁ = (φₖ − 1/k!)/z.

    The series is summed for |z| ≤ 1 (20 terms: truncation below 1e-19) and the recursion used
    beyond, where it loses at most a few digits' worth of ε-machine to cancellation.
    """
    if abs(argument) <= 1.0:
        sums = []
        for order in (1, 2, 3):
            term = 1.0 / math.factorial(order)
            total = term
            for index in range(1, _SERIES_TERMS):
                term *= argument / (index + order)
                total += term
            sums.append(total)
        return sums[0], sums[1], sums[2]
    first = math.expm1(argument) / argument
    second = (first - 1.0) / argument
    return first, second, (second - 0.5) / argument


def _plant_zoh(inertia: float, motor_time_constant: float, duration: float) -> _Held:
    """Exact ZOH of the axis plant over ``duration``: (e^{At}, ∫₀ᵗ e^{Aσ} dσ [B_u, E_d]).

    Double integrator (x, w) with torque u/J and disturbance d held; with a motor lag T_m,
    τ̇ₐ = (u − τₐ)/T_m adds e^{−t/T_m} terms, written with z = −t/T_m and the φ-functions of
    :func:`_phi_functions` so that neither a short period nor a long lag cancels:
    w(t) − w₀ = (t φ₁ τₐ₀ + λt² φ₂ u)/J and x(t) − x₀ − w₀t = (t² φ₂ τₐ₀ + λt³ φ₃ u)/J,
    λ = 1/T_m (docs/theory.md §8).
    """
    t, gain = duration, 1.0 / inertia
    if motor_time_constant <= 0.0:
        transition = np.array([[1.0, t], [0.0, 1.0]])
        integral = np.array([[0.5 * gain * t * t, 0.5 * t * t], [gain * t, t]])
        return _Held(transition, integral)
    rate = 1.0 / motor_time_constant
    first, second, third = _phi_functions(-rate * t)
    transition = np.array(
        [
            [1.0, t, gain * t * t * second],
            [0.0, 1.0, gain * t * first],
            [0.0, 0.0, math.exp(-rate * t)],
        ]
    )
    integral = np.array(
        [
            [gain * rate * t**3 * third, 0.5 * t * t],
            [gain * rate * t * t * second, t],
            [rate * t * first, 0.0],
        ]
    )
    return _Held(transition, integral)


_TAYLOR_DEGREE = 16


def _zoh_pair(state_matrix: Array, input_matrix: Array, duration: float) -> _Held:
    """(e^{At}, ∫₀ᵗ e^{Aσ} dσ B) for t = ``duration``, from the exponential of [[A, B], [0, 0]]t.

    The exponential of this small matrix is its Taylor series of degree 16 after scaling by 2⁻ˢ
    to a 1-norm ≤ 1/2 (truncation below 1e-19), then squared s times. For these 4 × 4 to 6 × 6
    matrices that is a few dozen numpy products, where scipy.linalg.expm's Padé code pays the
    BLAS thread start-up on every call; the tests compare the two at rtol 1e-12.
    """
    n, m = input_matrix.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n] = state_matrix
    augmented[:n, n:] = input_matrix
    augmented *= duration
    norm = float(np.max(np.sum(np.abs(augmented), axis=0)))
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    augmented /= 2.0**squarings
    identity = np.eye(n + m)
    exponential = identity + augmented / _TAYLOR_DEGREE
    for degree in range(_TAYLOR_DEGREE - 1, 0, -1):
        exponential = identity + (augmented @ exponential) / degree
    for _ in range(squarings):
        exponential = exponential @ exponential
    return _Held(exponential[:n, :n], exponential[:n, n:])


def zoh_input_matrix(state_matrix: Array, input_matrix: Array, duration: float) -> Array:
    """Return ∫₀ᵗ e^{Aσ} dσ B for t = ``duration`` (the ZOH input matrix).

    Parameters
    ----------
    state_matrix : ndarray, shape (n, n)
        A.
    input_matrix : ndarray, shape (n, m)
        B.
    duration : float
        t in s (0 gives zeros).
    """
    return _zoh_pair(state_matrix, input_matrix, duration).integral


@dataclass(frozen=True)
class LoopMatrices:
    """State-space matrices of one axis's loop broken at the torque input.

    Attributes
    ----------
    A, B, C : ndarray
        Open loop from the actuator's torque input (N·m) to the law's output u (N·m):
        ξ' = A ξ + B u_in, u_out = C ξ (no feedthrough). ξ' is ξ̇, or ξₖ₊₁ when sampled.
    disturbance_input : ndarray, shape (n, 1)
        How d (rad/s²) enters ξ' (held over each period when sampled).
    attitude_output : ndarray, shape (1, n)
        Row that picks the attitude error x (rad).
    sample_period : float or None
        T in s; ``None`` for continuous time.
    state_names : tuple of str
        Name of each state.
    """

    A: Array
    B: Array
    C: Array
    disturbance_input: Array
    attitude_output: Array
    sample_period: float | None
    state_names: tuple[str, ...]

    @property
    def closed_loop_matrix(self) -> Array:
        """A + B C, the loop closed (u_in = u_out)."""
        return self.A + self.B @ self.C


@dataclass(frozen=True)
class AxisLoop:
    """The parameters of one axis's linearised loop (the simulator's semantics).

    Attributes
    ----------
    inertia : float
        J of the axis in kg·m² (the law's and the plant's).
    alpha_odd, alpha_even : float
        α1 and α2 of the axis in 1/s (paper eq. 11).
    k1, k2 : float
        Observer gains in 1/s and 1/s² (paper eq. 3).
    epsilon : float
        Observer inertia error, Ĵ = J(1 + ε) (paper eq. 16); > −1.
    motor_time_constant : float
        T_m in s; 0 means no lag.
    sample_period : float or None
        T in s; ``None`` for the continuous-time loop.
    computation_delay : float
        D in s between a tick and its torque reaching the actuator (sampled loops only).
    """

    inertia: float
    alpha_odd: float
    alpha_even: float
    k1: float
    k2: float
    epsilon: float = 0.0
    motor_time_constant: float = 0.0
    sample_period: float | None = None
    computation_delay: float = 0.0

    def __post_init__(self) -> None:
        if not self.inertia > 0.0:
            raise ValueError(f"inertia must be positive, got {self.inertia!r}")
        if not self.epsilon > -1.0:
            raise ValueError(f"epsilon must be > −1, got {self.epsilon!r}")
        if not self.motor_time_constant >= 0.0:
            raise ValueError(f"motor_time_constant must be ≥ 0, got {self.motor_time_constant!r}")
        if self.sample_period is not None and not self.sample_period > 0.0:
            raise ValueError(f"sample_period must be positive, got {self.sample_period!r}")
        if not self.computation_delay >= 0.0:
            raise ValueError(f"computation_delay must be ≥ 0, got {self.computation_delay!r}")
        if self.computation_delay > 0.0 and self.sample_period is None:
            raise ValueError("computation_delay needs a sample period")

    def with_changes(self, **changes: float | None) -> AxisLoop:
        """Return a copy with some parameters changed."""
        return replace(self, **changes)

    @property
    def sampled(self) -> bool:
        """True when the loop has a sample period."""
        return self.sample_period is not None

    def _plant(self) -> tuple[Array, Array, Array, list[str]]:
        """Continuous plant (x, w[, τₐ]) from the actuator input: A, B_u, E_d, names."""
        if self.motor_time_constant > 0.0:
            lag = 1.0 / self.motor_time_constant
            a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0 / self.inertia], [0.0, 0.0, -lag]])
            b = np.array([[0.0], [0.0], [lag]])
            e = np.array([[0.0], [1.0], [0.0]])
            return a, b, e, ["attitude error x", "rate w", "applied torque τa"]
        a = np.array([[0.0, 1.0], [0.0, 0.0]])
        b = np.array([[0.0], [1.0 / self.inertia]])
        e = np.array([[0.0], [1.0]])
        return a, b, e, ["attitude error x", "rate w"]

    def _law_rows(self, plant_size: int) -> tuple[Array, Array]:
        """u = K_p · plant + K_c · (ω̂, d̂) (paper eq. 11 linearised), rows in N·m per unit."""
        stiffness = self.alpha_odd * (self.alpha_even - self.alpha_odd)
        plant_row = np.zeros(plant_size)
        plant_row[0] = -self.inertia * stiffness
        plant_row[1] = -self.inertia * self.alpha_even
        return plant_row, np.array([0.0, -self.inertia])

    def matrices(self) -> LoopMatrices:
        """Assemble the open loop broken at the torque input (continuous or sampled)."""
        if self.sample_period is None:
            return self._continuous()
        return self._sampled()

    @property
    def _observer_gain(self) -> float:
        """1/Ĵ in 1/(kg·m²): how the observer maps its told torque to acceleration."""
        return 1.0 / (self.inertia * (1.0 + self.epsilon))

    def _continuous(self) -> LoopMatrices:
        plant_a, plant_b, plant_e, names = self._plant()
        size = plant_a.shape[0]
        plant_row, observer_row = self._law_rows(size)
        gain = self._observer_gain
        n = size + 2
        a = np.zeros((n, n))
        a[:size, :size] = plant_a
        # observer: ω̂̇ = u/Ĵ + k1 (w − ω̂) + d̂, d̂̇ = k2 (w − ω̂), with u the law's output
        a[size:, 1] = (self.k1, self.k2)
        a[size:, size:] = ((-self.k1, 1.0), (-self.k2, 0.0))
        a[size, :size] += gain * plant_row
        a[size, size:] += gain * observer_row
        b = np.zeros((n, 1))
        b[:size] = plant_b
        c = np.concatenate((plant_row, observer_row))[None, :]
        e = np.zeros((n, 1))
        e[:size] = plant_e
        attitude = np.zeros((1, n))
        attitude[0, 0] = 1.0
        return LoopMatrices(a, b, c, e, attitude, None, (*names, "rate estimate ω̂", "estimate d̂"))

    def _sampled(self) -> LoopMatrices:
        plant_a, _, _, names = self._plant()
        size = plant_a.shape[0]
        plant_row, observer_row = self._law_rows(size)
        gain = self._observer_gain
        observer_a = np.array([[-self.k1, 1.0], [-self.k2, 0.0]])
        rate_gain = np.array([self.k1, self.k2])
        period = float(self.sample_period)
        size = plant_a.shape[0]
        ticks = math.floor(self.computation_delay / period + 1e-12)
        fraction = self.computation_delay / period - ticks
        if fraction < 1e-12:
            fraction = 0.0
        lag = self.motor_time_constant
        held = _plant_zoh(self.inertia, lag, (1.0 - fraction) * period)
        late = held.integral[:, :1]
        if fraction > 0.0:
            first = _plant_zoh(self.inertia, lag, fraction * period)
            transition = held.transition @ first.transition
            early = held.transition @ first.integral[:, :1]
            disturbance = held.integral[:, 1:] + held.transition @ first.integral[:, 1:]
        else:
            transition, early, disturbance = held.transition, None, held.integral[:, 1:]
        # torques u_{k−j} the plant sees this period: j = ticks (late part), ticks+1 (early)
        contributions = {ticks: late}
        if early is not None:
            contributions[ticks + 1] = early
        memory = max(contributions)
        n = size + memory + 2
        a = np.zeros((n, n))
        b = np.zeros((n, 1))
        a[:size, :size] = transition
        for lag_ticks, matrix in contributions.items():
            if lag_ticks == 0:
                b[:size] += matrix
            else:
                a[:size, size + lag_ticks - 1] += matrix[:, 0]
        if memory > 0:
            b[size, 0] = 1.0
            for index in range(1, memory):
                a[size + index, size + index - 1] = 1.0
        observer = slice(size + memory, n)
        observer_zoh = _zoh_pair(observer_a, np.eye(2), period)
        observer_transition, observer_integral = observer_zoh.transition, observer_zoh.integral
        law = np.zeros(n)
        law[:size] = plant_row
        law[observer] = observer_row
        # x_obs ← Φ x_obs + Γ (u/Ĵ + k1 w, k2 w) with uₖ the law's output at this tick
        a[observer, observer] = observer_transition
        a[observer, 1] += observer_integral @ rate_gain
        a[observer, :] += np.outer(observer_integral[:, 0], gain * law)
        e = np.zeros((n, 1))
        e[:size] = disturbance
        attitude = np.zeros((1, n))
        attitude[0, 0] = 1.0
        delay_names = tuple(f"torque of tick k−{index}" for index in range(1, memory + 1))
        return LoopMatrices(
            a, b, law[None, :], e, attitude, period,
            (*names, *delay_names, "rate estimate ω̂", "estimate d̂"),
        )  # fmt: skip

    def loop_transfer(self) -> StateSpace:
        """L = −(actuator input → law output), the loop broken at the torque input."""
        matrices = self.matrices()
        return StateSpace(
            matrices.A, matrices.B, -matrices.C, np.zeros((1, 1)), matrices.sample_period
        )

    def disturbance_to_attitude(self) -> StateSpace:
        """The closed loop from d (rad/s², held per period when sampled) to x (rad)."""
        matrices = self.matrices()
        return StateSpace(
            matrices.closed_loop_matrix,
            matrices.disturbance_input,
            matrices.attitude_output,
            np.zeros((1, 1)),
            matrices.sample_period,
        )

    def closed_loop_poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of the closed loop: s-plane (rad/s) or z-plane (dimensionless)."""
        return np.linalg.eigvals(self.matrices().closed_loop_matrix)

    def stability_measure(self) -> float:
        """max Re λ in rad/s (continuous) or max |z| − 1 (sampled); negative when stable."""
        poles = self.closed_loop_poles()
        if self.sampled:
            return float(np.max(np.abs(poles)) - 1.0)
        return float(np.max(poles.real))

    def is_stable(self) -> bool:
        """Whether every closed-loop pole lies strictly inside the stability region."""
        return self.stability_measure() < 0.0
