"""Closed loops of amsv-blocks, composed with ``control.interconnect``.

``systems.loops`` builds the path-following loops (FT-ESO-LOS, ALOS, ILOS)
around any vessel with the vessel signal contract, ``systems.scenario``
holds a test case (the paper's in one place), ``systems.start`` starts a
loop consistently (``initial_state``) and draws its inputs, and
``systems.spec`` says what one run is (``RunSpec``) and ``systems.run``
runs it (``run``, ``run_many``: the one runner).
Installed as ``amsv_blocks.systems``::

    from amsv_blocks.systems import build_loop, RunSpec, PAPER_SCENARIO
    from amsv_blocks.systems.run import run, run_many

``run`` is not exported here: ``amsv_blocks.systems.run`` stays the module.
"""

from .loops import GUIDANCE_LAWS, VESSEL_MODELS, build_loop
from .run import RunResult, run_many, run_scenario
from .spec import RunSpec, time_grid
from .start import initial_state, scenario_initial_state
from .scenario import PAPER_SCENARIO, Scenario, quick_scenario

__all__ = [
    "build_loop",
    "initial_state",
    "scenario_initial_state",
    "run_scenario",
    "RunSpec",
    "run_many",
    "time_grid",
    "Scenario",
    "PAPER_SCENARIO",
    "quick_scenario",
    "RunResult",
    "GUIDANCE_LAWS",
    "VESSEL_MODELS",
]
