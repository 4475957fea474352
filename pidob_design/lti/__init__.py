"""Numeric LTI analysis of the observer and controller: poles, sweeps, gain design, bounds.

Main entry points (each loads its module on first use):

- :func:`analyze_observer` — per-axis poles, bandwidths, noise, ‖h‖₁, discrete check
  (:class:`ObserverAnalysis`; docs/theory.md §3–5, §11);
- :func:`compute_bounds` — the bounds chain bζ → b_e → attitude error with verdicts
  (:class:`BoundsReport`; docs/theory.md §7–9);
- :func:`analyze_loop` — margins, poles and robustness of the whole linearised loop
  (:class:`LoopAnalysis`);
- :func:`design_gains` — k1, k2 from a pair of specifications (:class:`GainDesign`);
- :func:`sweep_design`, :func:`rho_sweep` — ρ sweeps under the three scaling laws
  (docs/theory.md §6), and :func:`bandwidth_noise_frontier`;
- :func:`design_space_map` — a k1–k2 grid with the regions meeting each requirement;
- :func:`check_discretisation` — forward-Euler and ZOH checks at a sample period;
- :func:`switching_analysis` — region of attraction of α2 = β/|z2| (docs/theory.md §9).

python-control, scipy.signal and sympy are not imported by any of these unless a method that
returns a python-control object (``to_statespace``, ``transfer_functions``) is called.
"""

from __future__ import annotations

from pidob_design.lazy import lazy_exports

_EXPORTS = {
    "AxisAnalysis": "pidob_design.lti.observer_analysis",
    "AxisBounds": "pidob_design.lti.axis_bounds",
    "BandwidthNoiseFrontier": "pidob_design.lti.sweep",
    "BoundsReport": "pidob_design.lti.bounds",
    "DesignSweep": "pidob_design.lti.sweep",
    "DiscreteCheck": "pidob_design.lti.discrete",
    "GainDesign": "pidob_design.lti.gain_design",
    "GainGrid": "pidob_design.lti.design_map",
    "LoopAnalysis": "pidob_design.lti.loop",
    "ObserverAnalysis": "pidob_design.lti.observer_analysis",
    "RhoSweep": "pidob_design.lti.sweep",
    "SwitchingAnalysis": "pidob_design.lti.switching",
    "analyze_loop": "pidob_design.lti.loop",
    "analyze_observer": "pidob_design.lti.observer_analysis",
    "bandwidth_noise_frontier": "pidob_design.lti.sweep",
    "check_discretisation": "pidob_design.lti.discrete",
    "compute_bounds": "pidob_design.lti.bounds",
    "design_gains": "pidob_design.lti.gain_design",
    "design_space_map": "pidob_design.lti.design_map",
    "rho_sweep": "pidob_design.lti.sweep",
    "sweep_design": "pidob_design.lti.sweep",
    "switching_analysis": "pidob_design.lti.switching",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
