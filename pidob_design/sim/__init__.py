"""Time-domain verification: the nonlinear closed loop, batched RK4, Monte Carlo, python-control.

Main entry points:

- :func:`simulate` — one run with full traces (:class:`SimulationResult`);
- :func:`simulate_batch` — many runs in one vectorised integration (:class:`BatchResult`);
- :func:`run_montecarlo` — seeded Monte Carlo with envelopes (:class:`MonteCarloResult`);
- :func:`closed_loop_iosys` — the loop as a ``control.NonlinearIOSystem``;
- :func:`paper_figures` — the data behind the paper's Fig. 3 and Fig. 4;
- :func:`validate_bounds` — simulated peaks set against the guaranteed bounds
  (:class:`BoundValidation`);
- :class:`PIDisturbanceObserver`, :class:`CompositeController` — embeddable objects.

Each name loads its module on first use: the simulation itself needs numpy and scipy.linalg
only, and python-control is imported only by :func:`closed_loop_iosys`.
"""

from pidob_design.lazy import lazy_exports

_EXPORTS = {
    "COMPENSATIONS": "pidob_design.sim.controllers",
    "BacksteppingController": "pidob_design.sim.controllers",
    "BacksteppingLaw": "pidob_design.sim.controllers",
    "BatchResult": "pidob_design.sim.results",
    "BoundValidation": "pidob_design.sim.bound_check",
    "CompositeController": "pidob_design.sim.controllers",
    "DisturbanceModel": "pidob_design.sim.disturbances",
    "DisturbanceParameters": "pidob_design.sim.disturbances",
    "Metrics": "pidob_design.sim.metrics",
    "MonteCarloResult": "pidob_design.sim.montecarlo",
    "PIDisturbanceObserver": "pidob_design.sim.observer",
    "PaperFigureData": "pidob_design.sim.paper",
    "SimulationResult": "pidob_design.sim.results",
    "closed_loop_initial_state": "pidob_design.sim.iosys",
    "closed_loop_iosys": "pidob_design.sim.iosys",
    "draw_samples": "pidob_design.sim.sampling",
    "mismatch_epsilon": "pidob_design.sim.engine",
    "paper_figures": "pidob_design.sim.paper",
    "run_montecarlo": "pidob_design.sim.montecarlo",
    "simulate": "pidob_design.sim.engine",
    "simulate_batch": "pidob_design.sim.engine",
    "validate_bounds": "pidob_design.sim.bound_check",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
