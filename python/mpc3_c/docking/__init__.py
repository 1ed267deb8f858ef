"""The paper's application (Sec. IV): TPODS CubeSat docking with multi-mode guidance.

A scenario (``Scenario``, TOML/JSON) describes the bodies, limits, controller, true dynamics and
guidance; ``run`` flies one closed loop (one or two chasers) and ``run_campaign`` maps runs over a
process pool or a dask cluster. ``python -m mpc3_c.docking --help`` is the command line; the
choices and the measured figures are in docs/docking.md.

Modules: scenario (dataclasses, loading, checks), geometry (bodies, ports, camera cone), dynamics
(6-DoF plant, thrusters, attitude PD, HCW, RK4), control (the MPC³ controller and its keep-out
scene), guidance (modes, switching, routing), simulation (one run), metrics, campaign, plots, cli.
"""

from .campaign import executor, run_campaign
from .guidance import Guidance, Mode, route
from .metrics import campaign_summary
from .scenario import Scenario, ScenarioError
from .simulation import RunOptions, RunResult, run

__all__ = ["Guidance", "Mode", "RunOptions", "RunResult", "Scenario", "ScenarioError",
           "campaign_summary", "executor", "route", "run", "run_campaign"]
