"""Numeric LTI analysis of the observer and controller: poles, sweeps, gain design, bounds."""
