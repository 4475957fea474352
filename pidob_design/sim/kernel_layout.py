"""The compiled kernel's argument layout, per-block buffer, numba options and lane arithmetic.

The loop's constants are tuples (passed by value, so that the compiler knows no store changes
them and keeps them in registers across the lanes): ``flags`` (int) at the ``F_*`` indices,
``scalars`` at the ``S_*`` indices, ``vectors`` rows of three flattened (``3 * V_* + axis``),
``mixer`` B⁻¹ then the torque rows of B flattened (``4 * row + column``, torque rows from 16),
``zoh`` Φ then Γ of the sampled observer flattened (``12 * matrix + 4 * axis + 2 * i + j``).

Everything that varies per sample lives in one flat ``lanes`` buffer of ``ROWS * LANES``
floats: the value of row ``r`` for lane ``s`` is ``lanes[r * LANES + s]`` (the ``R_*`` rows).
Every row an operation reads or writes is a compile-time constant (choices between rows are
made by copying into fixed rows), so that the compiler proves the lane loops free of
dependences and turns them into SIMD instructions; :func:`sin_cos` is sine and cosine in plain
arithmetic that such a loop runs lane-parallel.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pidob_design.sim.kernel_cache import cache_on_disk
from pidob_design.sim.results import TRACE_FIELDS

__all__ = [
    "CHANNEL_ORDER",
    "LANES",
    "ROWS",
    "SIGNAL_WIDTH",
    "jit",
    "jit_inline",
    "lane_count",
    "sin_cos",
    "unsigned",
]


def jit(function):
    """Compile ``function`` with numba, cached on disk when a cache directory is writable.

    numba keeps the machine code in ``NUMBA_CACHE_DIR`` if set, else next to this file
    (``__pycache__``) or, when that is read-only, in the user's cache directory; with none
    writable it compiles in memory at each process's first call. The cache is stamped with all
    the kernel's sources (:mod:`~pidob_design.sim.kernel_cache`): an edit of ``kernel.py``,
    ``kernel_model.py`` or this file recompiles every kernel function.
    """
    # Without the reference-counting runtime (``_nrt=False``) arrays passed between the
    # kernel's functions cost nothing; with it every call would pay atomic increments and
    # decrements per array argument, several times the arithmetic. The kernel therefore
    # allocates nothing: its work arrays come from the caller.
    options = {"nogil": True, "error_model": "numpy", "_nrt": False}
    return _cached(numba.njit(**options)(function))


def jit_inline(function):
    """:func:`jit`, inlined into its callers at numba's level (small scalar helpers: a call
    would pass every array argument as a structure and cost more than the arithmetic)."""
    options = {"nogil": True, "error_model": "numpy", "_nrt": False, "inline": "always"}
    return _cached(numba.njit(**options)(function))


def _cached(dispatcher):
    try:
        return cache_on_disk(dispatcher)
    except RuntimeError:  # no writable cache directory: compile in memory
        return dispatcher


CHANNEL_ORDER: tuple[str, ...] = TRACE_FIELDS
"""Signal order of the kernel's ``offsets`` argument: a run's trace fields (widths as in
``closedloop.CHANNELS``)."""
SIGNAL_WIDTH = 38
"""Columns of all signals together: ten of three, two of four."""

# flags
F_FULL_KINEMATICS = 0
F_COMPENSATION = 1  # 0 composite, 1 none, 2 ideal
F_SWITCHING = 2  # 0 constant law, 1 sign, 2 boundary layer (tanh), 3 saturation
F_SAMPLED = 3
F_LAG = 4  # 0 none, 1 torque, 2 rotor speeds
F_MIXER = 5
F_PAPER_DISTURBANCE = 6
F_CONSTANT_DISTURBANCE = 7
F_DISPERSED = 8
F_NOISY = 9
F_SUBSTEPS = 10
F_STEPS = 11
F_GROWTH_WINDOWS = 12
F_GROWTH_RUN = 13
F_TORQUE_LIMIT = 14
F_MAX_TORQUE = 15
F_COUNT = 16

# scalars
S_STEP = 0
S_PERIOD = 1
S_LAG = 2
S_HOVER_THRUST = 3
S_THRUST_LOW = 4
S_THRUST_HIGH = 5
S_THRUST_CONSTANT = 6
S_BOUNDARY_LAYER = 7
S_STATE_LIMIT = 8
S_ATTITUDE_LIMIT = 9
S_TRANSIENT = 10
S_WINDOW = 11
S_GROWTH_FACTOR = 12
S_TORQUE_TOLERANCE = 13
S_GIMBAL_STOP = 14
S_GIMBAL_WARNING = 15
S_ESTIMATION_START = 16
S_COUNT = 17


# vectors
V_INERTIA = 0
V_PLANT_COEFFICIENTS = 1
V_K1 = 2
V_K2 = 3
V_ALPHA_ODD = 4
V_ALPHA_ODD_SQUARED = 5
V_ALPHA_EVEN = 6
V_BETA = 7
V_LAW_INERTIA = 8
V_LAW_GYROSCOPIC = 9
V_TARGET = 10
V_CONSTANT_DISTURBANCE = 11
V_TORQUE_LIMIT = 12
V_MAX_TORQUE = 13
V_COUNT = 14


# columns of the per-sample ``held`` array (values held over a controller tick)
H_NOISE = 0  # 6: attitude noise, gyro noise
H_COMMAND = 6  # 3: torque command
H_OBSERVER_TORQUE = 9  # 3: torque the observer is told of (after allocation)
H_SPEED = 12  # 4: rotor-speed command
H_SATURATED = 16  # 4: rotor saturation flags (0 or 1)
H_COUNT = 20

# rows of the accumulated metrics, (M_COUNT, samples, 4) in the kernel's arguments and
# 4 · M_COUNT rows of the lanes buffer (MetricAccumulator fields)
M_SETTLE = 0  # settle_time
M_PENDING = 1  # pending (0 or 1): the last point was outside the band
M_MAX_LATE = 2  # max_late
M_SQUARES = 3  # square_sum
M_SQUARES_LATE = 4  # square_sum_late
M_PEAK_TORQUE = 5  # peak_torque
M_MAX_ESTIMATION = 6  # max_estimation
M_SIGN_CHANGES = 7  # sign_changes
M_PREVIOUS_SIGN = 8  # previous_sign (NaN before the first late point)
M_PEAK_SPEED = 9  # peak_speed
M_SATURATED = 10  # saturated_points
M_PENDING_SATURATED = 11  # _pending_saturated
M_COUNT = 12

LANES = 16
"""Samples integrated side by side (four AVX2 registers of float64)."""
MAX_WIDTH = 16
"""Most state columns: 12, and four rotor speeds or three lagged torques."""

# rows of the lanes buffer
R_STATE = 0  # MAX_WIDTH: the state at the current point
R_STAGE = R_STATE + MAX_WIDTH  # MAX_WIDTH: the RK4 stage state
R_SLOPES = R_STAGE + MAX_WIDTH  # 3 × MAX_WIDTH: k1 … k3 (k4 stays in the derivative rows)
R_HELD = R_SLOPES + 3 * MAX_WIDTH  # H_COUNT: values held over a controller tick
R_PER_SAMPLE = R_HELD + H_COUNT  # 12: Ĵ, its gyroscopic coefficients, disturbance scale, bias
R_OBSERVER = R_PER_SAMPLE + 12  # 6: the sampled observer's (ω̂, d̂) between ticks
R_SIGNALS = R_OBSERVER + 6  # SIGNAL_WIDTH: the signals of the current point
R_WINDOW = R_SIGNALS + SIGNAL_WIDTH  # 2: growth-window index and closed-window count
R_STEPPING = R_WINDOW + 2  # 1: 1.0 where the lane takes the step to the next point
# intermediate rows of one evaluation, three each unless said
R_DISTURBANCE = R_STEPPING + 1  # d
R_MEASURED = R_DISTURBANCE + 3  # measured rates ω + noise
R_MEASURED_ATTITUDE = R_MEASURED + 3  # measured attitude Θ + noise
R_COMMAND = R_MEASURED_ATTITUDE + 3  # the law's torque command u
R_APPLIED = R_COMMAND + 3  # the torque after clipping and allocation
R_DELIVERED = R_APPLIED + 3  # the torque the plant receives (after the lag)
R_RATES = R_DELIVERED + 3  # Θ̇ of the state
R_LAW_RATES = R_RATES + 3  # Θ̇ as measured (the law's)
R_WANTED = R_LAW_RATES + 3  # the law's wanted acceleration v
R_ACCELERATION = R_WANTED + 3  # ω̇
R_TRIGONOMETRY = R_ACCELERATION + 3  # 4: sin φ, cos φ, sin θ or tan θ, cos θ
R_THRUST = R_TRIGONOMETRY + 4  # 4: clipped rotor thrusts
R_CANCELLED = R_THRUST + 4  # the disturbance the law cancels
R_PRODUCTS = R_CANCELLED + 3  # ω₂ω₃, ω₁ω₃, ω₁ω₂ of the state
R_MEASURED_PRODUCTS = R_PRODUCTS + 3  # the same of the measured rates
R_BAND = R_MEASURED_PRODUCTS + 3  # 1: settling band, rad
R_METRICS = R_BAND + 1  # 4 · M_COUNT: the accumulated metrics (kernel.M_*), four columns each
R_SUSPECT = R_METRICS + 4 * M_COUNT  # 1: 1.0 where the state after a step may have diverged
R_DERIVATIVE = R_SUSPECT + 1  # MAX_WIDTH: the right-hand side of the stage rows
ROWS = R_DERIVATIVE + MAX_WIDTH


unsigned = np.uint64
"""Index cast for the ``lanes`` buffer: ``lanes[unsigned(row + s)]``. numba wraps a negative
signed index (``i + size`` when ``i < 0``), a select per access that the loop vectoriser cannot
see through when the row is known only at run time (a runtime state width, or the source rows
of a right-hand-side evaluation): the loop then runs lane by lane. An unsigned index has no
such wrap, so every lane loop is a plain strided loop and vectorises."""


@jit_inline
def lane_count(lanes):
    """:data:`LANES`, read from the size of ``lanes`` at run time.

    numba leaves LLVM's straight-line (SLP) vectoriser off, and a loop of a constant eight or
    sixteen trips is unrolled before the loop vectoriser sees it; a trip count known only at
    run time keeps each lane loop a loop, which the loop vectoriser turns into SIMD
    instructions (its dependence check passes: rows are a constant LANES apart)."""
    return lanes.size // ROWS


# sin and cos of the C library's fdlibm lineage (musl's __sin, __cos and Cody–Waite reduction
# by π/2 in three parts), written in plain arithmetic so that the loop vectoriser can run
# them lane-parallel: a C-library call in a lane loop is made lane by lane
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00  # first 33 bits of π/2
_PIO2_2 = 6.07710050630396597660e-11  # next 33 bits
_PIO2_3 = 2.02226624871116645580e-21  # the rest
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@jit_inline
def sin_cos(x):
    """(sin x, cos x) within 1.2e-16 absolute of the C library's for |x| < 2²⁰·π/2 (exact
    reduction: n·π/2 in 33-bit parts); beyond, the reduction loses digits."""
    n = math.floor(x * _TWO_OVER_PI + 0.5)
    r = x - n * _PIO2_1
    r = r - n * _PIO2_2
    r = r - n * _PIO2_3
    z = r * r
    w = z * z
    odd_terms = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    sine = r + (z * r) * (_S1 + z * odd_terms)
    even_terms = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    half = 0.5 * z
    one = 1.0 - half
    cosine = one + (((1.0 - one) - half) + z * even_terms)
    quadrant = n - 4.0 * math.floor(0.25 * n)
    odd = quadrant == 1.0 or quadrant == 3.0
    sine, cosine = (cosine, sine) if odd else (sine, cosine)
    sine = -sine if quadrant >= 2.0 else sine
    cosine = -cosine if (quadrant == 1.0 or quadrant == 2.0) else cosine
    return sine, cosine
