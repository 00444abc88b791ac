"""Closed loops of amsv-blocks, composed with ``control.interconnect``.

``systems.loops`` builds the path-following loops (FT-ESO-LOS, ALOS, ILOS)
around any vessel with the vessel signal contract, ``systems.scenario``
holds a test case (the paper's in one place) and ``systems.run`` starts a
loop consistently (``initial_state``) and simulates it over a scenario
(``run_scenario``). Installed as ``amsv_blocks.systems``::

    from amsv_blocks.systems import build_loop, initial_state, run_scenario, PAPER_SCENARIO
"""

from .loops import GUIDANCE_LAWS, VESSEL_MODELS, build_loop
from .run import RunResult, initial_state, run_scenario, scenario_initial_state
from .scenario import PAPER_SCENARIO, Scenario, quick_scenario

__all__ = [
    "build_loop",
    "initial_state",
    "scenario_initial_state",
    "run_scenario",
    "Scenario",
    "PAPER_SCENARIO",
    "quick_scenario",
    "RunResult",
    "GUIDANCE_LAWS",
    "VESSEL_MODELS",
]
