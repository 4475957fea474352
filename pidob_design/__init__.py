"""pidob_design: design, verify and defend a PI disturbance observer + backstepping
attitude controller for quadrotors.

The front of the library (each name loads its module on first use, so ``import pidob_design``
imports no numerics):

- ``load_design``, ``Design`` — design files and presets;
- ``analyze`` (observer per axis), ``bounds`` (guaranteed bounds), ``loop`` (margins and
  robustness of the linearised loop), ``design_gains``, ``sweep`` (ρ sweeps);
- ``simulate``, ``montecarlo`` — the nonlinear closed loop;
- ``report`` (callable package: the design-review report), ``compare``, ``explore``.

Examples
--------
>>> import pidob_design
>>> design = pidob_design.load_design("paper")
>>> design.observer.k1, design.observer.k2
((10.0, 10.0, 10.0), (100.0, 100.0, 100.0))
"""

import os
import signal
import sys


def exit_while_starting(signum: int, frame: object) -> None:
    """SIGINT while the command line is still importing: one line, exit status 130."""
    os.write(2, b"error: interrupted\n")
    os._exit(130)


def _launched_as_command() -> bool:
    """True when this process is the ``pidob`` script or ``python -m pidob_design``."""
    words = getattr(sys, "orig_argv", sys.argv)
    as_module = any(
        (word == "-m" and following == "pidob_design") or word == "-mpidob_design"
        for word, following in zip(words, [*words[1:], ""], strict=True)
    )
    return as_module or os.path.basename(sys.argv[0] if sys.argv else "") == "pidob"


if _launched_as_command() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
    signal.signal(signal.SIGINT, exit_while_starting)

from typing import TYPE_CHECKING  # noqa: E402 - after the handler: Ctrl-C here is one line

from pidob_design.lazy import lazy_exports  # noqa: E402

if TYPE_CHECKING:
    from pidob_design.design import Design as Design
    from pidob_design.design import load_design as load_design

_EXPORTS = {
    "__version__": "pidob_design.version:VERSION",
    "Design": "pidob_design.design.schema:Design",
    "load_design": "pidob_design.design.loader:load_design",
    "analyze": "pidob_design.lti.observer_analysis:analyze_observer",
    "bounds": "pidob_design.lti.bounds:compute_bounds",
    "loop": "pidob_design.lti.loop:analyze_loop",
    "design_gains": "pidob_design.lti.gain_design:design_gains",
    "sweep": "pidob_design.lti.sweep:sweep_design",
    "simulate": "pidob_design.sim.engine:simulate",
    "montecarlo": "pidob_design.sim.montecarlo:run_montecarlo",
    "explore": "pidob_design.explorer.page:explore",
    "report": "pidob_design.report",
    "compare": "pidob_design.report.comparison:build_comparison",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
