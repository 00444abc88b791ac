"""Named block-parameter sets: the paper's literal Section 6 gains and the limits-on loop's look-ahead.

The blocks' ``DEFAULT_PARAMS`` are the values the documentation runs:
``build_loop(law, path)``, ``run_scenario``, a scenario file and the
command line all get them when nothing is given. Two other sets are named
here; pass one to ``build_loop`` (``params``) or to
``Scenario.with_params`` to use it:

``PAPER_SECTION6``
    The gains exactly as the paper's Section 6 prints them, the look-ahead
    ``Delta = 5 L = 381 m`` of (34) included. The block defaults differ from
    it in that look-ahead only: (34) at 381 m brings a 30 m offset into the
    5 % band after about ``3.17 Delta / U`` s (1200 s at 3 m/s, against the
    paper's 45 s), so the blocks carry ``Delta = 15`` (the value the same
    estimate gives for 45 s, ``systems/scenario.py``). The paper has no
    heading command filter; the filter's ``omega_f = 1 rad/s`` is the
    block's own default in both.
``ACTUATOR_PARAMS``
    The overrides of the loop with the heading controller designed for the
    thrusters (``build_loop(heading="actuator")``, the default with
    ``actuator_limits=True``): the finite-time look-ahead that asks, at the
    30 m offset, the approach angle of a linear LOS at the paper's 381 m
    (``381 * 30^0.45 / 30 = 58.7`` m^0.45). The paper's 15 needs the paper's
    5 rad/s heading loop; behind the thrusters' 1 s lag no heading loop that
    rides the waves follows it (``docs/actuators.md``). ``build_loop`` puts
    them under the ``params`` given, so a key given wins.

Both are read-only mappings of block keys. ``Scenario.with_params(**PAPER_SECTION6)``
gives every law the keys its loop has; ``build_loop`` refuses a key its loop
lacks (``Delta`` in an ALOS loop, the TSM gains with ``heading="actuator"``).
The sea of Section 6 (H_1/3 = 3.8 m) is the scenario's ``hs_m``.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["PAPER_SECTION6", "ACTUATOR_PARAMS"]

#: The paper's Section 6 gains, literally (EQUATIONS.md "Simulation parameters"): block key -> value.
PAPER_SECTION6 = MappingProxyType({
    "Delta": 381.0,  # look-ahead "5 L" (m^rho2 in (34))
    "lambda1": 20.0, "lambda2": 400.0, "rho1": 0.9,  # FT-ESO (14)
    "rho2": 0.45, "k1": 0.5,  # FT-LOS (34), path-point law (35)
    "lambda3": 10.0, "lambda4": 25.0, "lambda5": 10.0, "lambda6": 25.0, "rho3": 0.9, "rho4": 0.9,  # FGO (45)-(46)
    "a_tsm": 5.0, "b_tsm": 0.5, "p1": 7, "q1": 9, "k4": 2.5,  # TSM heading (49)-(50)
    "k2": 20.0, "k3": 0.2,  # surge (48)
})  # fmt: skip

#: The limits-on loop's overrides (``heading="actuator"``): the finite-time look-ahead (m^rho2).
ACTUATOR_PARAMS = MappingProxyType({"Delta": 381.0 * 30.0**0.45 / 30.0})
