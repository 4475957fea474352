"""Observer gains from a ρ-scaling law, in plain numpy.

The symbolic layer derives the same laws in sympy (``pidob_design.symbolic.scaling``) and its
tests check that both agree; this twin exists because the design layer sits below it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.errors import UsageError

__all__ = ["SCALING_LAWS", "check_scaling_law", "scaled_gains"]

SCALING_LAWS: tuple[str, ...] = ("linear", "high-gain", "bandwidth")
"""The ρ-scaling laws of the observer gains (``observer.scaling.law``)."""


def check_scaling_law(law: str, key: str = "law") -> str:
    """Return ``law`` if it is one of the scaling laws, else raise the one error for it.

    Every layer that takes a law name (this module, the symbolic derivation, the numeric
    bridge, the paper audit) checks it here, so a bad name fails the same way everywhere.

    Raises
    ------
    UsageError
        ``"<key>: unknown scaling law '…' (expected one of …)"``; also a ``ValueError``.

    Examples
    --------
    >>> check_scaling_law("high-gain")
    'high-gain'
    """
    if law not in SCALING_LAWS:
        raise UsageError(f"{key}: unknown scaling law {law!r} (expected one of {SCALING_LAWS})")
    return law


def scaled_gains(
    law: str, rho: ArrayLike, k1_base: ArrayLike, k2_base: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (k1, k2) for scaling factor ρ under ``law``.

    Parameters
    ----------
    law : {"linear", "high-gain", "bandwidth"}
        ``linear``: k1 = ρ k1⁰, k2 = ρ k2⁰ (paper eq. 5). ``high-gain``: k1 = ρ k1⁰,
        k2 = ρ² k2⁰. ``bandwidth``: ω_o = ρ √k2⁰, k1 = 2 ω_o, k2 = ω_o² (Gao, ACC 2003);
        k1⁰ is not used.
    rho : array_like
        Scaling factor, dimensionless.
    k1_base, k2_base : array_like
        Base gains k1⁰ in 1/s and k2⁰ in 1/s².

    Returns
    -------
    k1, k2 : ndarray
        Gains in 1/s and 1/s², broadcast over the inputs.
    """
    check_scaling_law(law)
    rho = np.asarray(rho, dtype=float)
    k1_base = np.asarray(k1_base, dtype=float)
    k2_base = np.asarray(k2_base, dtype=float)
    if law == "linear":
        k1, k2 = rho * k1_base, rho * k2_base
    elif law == "high-gain":
        k1, k2 = rho * k1_base, rho**2 * k2_base
    elif law == "bandwidth":
        omega = rho * np.sqrt(k2_base)
        k1, k2 = 2.0 * omega + 0.0 * k1_base, omega**2 + 0.0 * k1_base
    else:  # pragma: no cover - check_scaling_law admits only the three laws above
        raise AssertionError(law)
    return np.asarray(k1, dtype=float), np.asarray(k2, dtype=float)
