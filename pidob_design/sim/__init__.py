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
"""

from pidob_design.sim.bound_check import BoundValidation, validate_bounds
from pidob_design.sim.controllers import (
    COMPENSATIONS,
    BacksteppingController,
    BacksteppingLaw,
    CompositeController,
)
from pidob_design.sim.disturbances import DisturbanceModel, DisturbanceParameters
from pidob_design.sim.engine import mismatch_epsilon, simulate, simulate_batch
from pidob_design.sim.iosys import closed_loop_initial_state, closed_loop_iosys
from pidob_design.sim.metrics import Metrics
from pidob_design.sim.montecarlo import MonteCarloResult, draw_samples, run_montecarlo
from pidob_design.sim.observer import PIDisturbanceObserver
from pidob_design.sim.paper import PaperFigureData, paper_figures
from pidob_design.sim.results import BatchResult, SimulationResult

__all__ = [
    "COMPENSATIONS",
    "BacksteppingController",
    "BacksteppingLaw",
    "BatchResult",
    "BoundValidation",
    "CompositeController",
    "DisturbanceModel",
    "DisturbanceParameters",
    "Metrics",
    "MonteCarloResult",
    "PIDisturbanceObserver",
    "PaperFigureData",
    "SimulationResult",
    "closed_loop_initial_state",
    "closed_loop_iosys",
    "draw_samples",
    "mismatch_epsilon",
    "paper_figures",
    "run_montecarlo",
    "simulate",
    "simulate_batch",
    "validate_bounds",
]
