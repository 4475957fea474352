"""Disturbances d(t, Θ, ω) in rad/s², vectorised over Monte Carlo samples.

A design's disturbance is the sum of a named model (``"none"`` or ``"paper"``, eq. 15), the
additive terms (constant, step, ramp, sinusoid) and the per-axis safe expressions of
``design.disturbance.expression``. The expressions arrive validated and compiled
(:class:`~pidob_design.design.expression.SafeExpression`); they are evaluated on arrays, and
their text is never executed.

Monte Carlo dispersion acts on the total: d_sample = scale ⊙ d + bias per axis
(:class:`DisturbanceParameters`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.expression import SafeExpression
from pidob_design.design.schema import Disturbance, DisturbanceTerm

__all__ = [
    "DisturbanceModel",
    "DisturbanceParameters",
    "paper_disturbance",
    "term_value",
]

Array = NDArray[np.float64]


def paper_disturbance(t: float | ArrayLike, attitude: ArrayLike) -> Array:
    """Return the disturbance of paper eq. 15 in rad/s².

    d = (0.5 + sin(φ + θ) + 0.2 sin t, 0.5 + sin((φ + θ)/2) + 0.2 sin 2t, 0.25).

    Parameters
    ----------
    t : float or array_like
        Time in s (broadcast against the attitude's leading axes).
    attitude : array_like, shape (..., 3)
        (φ, θ, ψ) in rad.
    """
    attitude = np.asarray(attitude, dtype=float)
    tilt = attitude[..., 0] + attitude[..., 1]
    if np.ndim(t) == 0:
        shape = tilt.shape
        slow, fast = 0.2 * math.sin(float(t)), 0.2 * math.sin(2.0 * float(t))
    else:
        t = np.asarray(t, dtype=float)
        shape = np.broadcast_shapes(tilt.shape, t.shape)
        slow, fast = 0.2 * np.sin(t), 0.2 * np.sin(2.0 * t)
    result = np.empty((*shape, 3), order="F")
    result[..., 0] = np.sin(tilt)
    result[..., 0] += 0.5 + slow
    result[..., 1] = np.sin(0.5 * tilt)
    result[..., 1] += 0.5 + fast
    result[..., 2] = 0.25
    return result


def term_value(term: DisturbanceTerm, t: float | ArrayLike) -> Array:
    """Return one additive term at time ``t`` (s), shape ``t.shape + (3,)``, in rad/s².

    ``constant``: value; ``step``: value for t ≥ start; ``ramp``: value·(t − start) for
    t ≥ start; ``sinusoid``: value·sin(frequency·t + phase).
    """
    t = np.asarray(t, dtype=float)[..., None]
    value = np.asarray(term.value)
    if term.kind == "constant":
        return np.broadcast_to(value, (*t.shape[:-1], 3)).copy()
    if term.kind == "step":
        return np.where(t >= term.start, value, 0.0)
    if term.kind == "ramp":
        return value * np.maximum(t - term.start, 0.0)
    if term.kind == "sinusoid":
        return value * np.sin(np.asarray(term.frequency) * t + np.asarray(term.phase))
    raise ValueError(f"unknown disturbance term kind {term.kind!r}")


@dataclass(frozen=True)
class DisturbanceParameters:
    """Per-sample dispersion of the disturbance: d_sample = scale ⊙ d + bias.

    Attributes
    ----------
    scale : ndarray, shape (samples, 3)
        Dimensionless amplitude factor per axis.
    bias : ndarray, shape (samples, 3)
        Additive bias per axis in rad/s².
    """

    scale: Array
    bias: Array

    @classmethod
    def nominal(cls, samples: int) -> DisturbanceParameters:
        """Scale 1 and bias 0 for every sample."""
        return cls(np.ones((samples, 3)), np.zeros((samples, 3)))

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.scale.shape[0])

    def is_nominal(self) -> bool:
        """True when every sample has scale 1 and bias 0."""
        return bool(np.all(self.scale == 1.0) and np.all(self.bias == 0.0))


class DisturbanceModel:
    """The disturbance of a design, callable on batched states.

    Parameters
    ----------
    disturbance : Disturbance
        ``design.disturbance``.
    parameters : DisturbanceParameters, optional
        Per-sample dispersion; none means nominal.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> model = DisturbanceModel(load_design("paper").disturbance)
    >>> model(0.0, [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]])
    array([[0.5 , 0.5 , 0.25]])
    """

    def __init__(
        self, disturbance: Disturbance, parameters: DisturbanceParameters | None = None
    ) -> None:
        self.disturbance = disturbance
        self.parameters = parameters
        self._expressions: tuple[SafeExpression, ...] = disturbance.expression or ()
        self._constant = np.zeros(3)
        self._timed: list[DisturbanceTerm] = []
        for term in disturbance.terms:
            if term.kind == "constant":
                self._constant = self._constant + np.asarray(term.value)
            else:
                self._timed.append(term)
        self._dispersed = parameters is not None and not parameters.is_nominal()

    @property
    def depends_on_state(self) -> bool:
        """True when d depends on the attitude or rates (not only on time)."""
        if self.disturbance.model == "paper":
            return True
        return any(set(item.variables) - {"t"} for item in self._expressions)

    def __call__(self, t: float, attitude: ArrayLike, rates: ArrayLike) -> Array:
        """Return d in rad/s², shape (samples, 3), at time ``t`` (s) for each sample's state.

        Parameters
        ----------
        t : float
            Time in s.
        attitude, rates : array_like, shape (samples, 3)
            (φ, θ, ψ) in rad and (p, q, r) in rad/s.
        """
        attitude = np.asarray(attitude, dtype=float)
        if self.disturbance.model == "paper":
            total = paper_disturbance(t, attitude)
        else:
            total = np.zeros(attitude.shape, order="F")
        if self._constant.any():
            total += self._constant
        for term in self._timed:
            total = total + term_value(term, t)
        if self._expressions:
            rates = np.asarray(rates, dtype=float)
            values = {
                "t": np.float64(t),
                "phi": attitude[..., 0],
                "theta": attitude[..., 1],
                "psi": attitude[..., 2],
                "p": rates[..., 0],
                "q": rates[..., 1],
                "r": rates[..., 2],
            }
            for axis, item in enumerate(self._expressions):
                total[..., axis] += item(**{name: values[name] for name in item.variables})
        if self._dispersed:
            total = self.parameters.scale * total + self.parameters.bias
        return total
