"""nhpid: geometric PID controllers for nonholonomic mechanical systems.

Load a spec, simulate its closed loop, certify its gains, sweep its basin of attraction and
drive a robot with its sampled-data controller, with numpy arrays throughout::

    import nhpid
    s = nhpid.load("specs/unicycle.nhpid")
    run = s.simulate(t_end=30)            # a Trajectory: run.t, run.q, run.v, run.V, ...
    ctl = s.controller()
    gamma, u = ctl.update(q, v, 0.01)     # one sample of the controller

``help(nhpid.System)`` lists every method; docs/python.md is the full reference.
"""

from ._nhpid import (
    Controller,
    ControlError,
    Error,
    SimulationError,
    SpecError,
    System,
    Trajectory,
    __version__,
    generate,
    load,
)
from ._report import Report

__all__ = [
    "Controller",
    "ControlError",
    "Error",
    "Report",
    "SimulationError",
    "SpecError",
    "System",
    "Trajectory",
    "__version__",
    "generate",
    "load",
]
