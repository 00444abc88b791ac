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
``tuned_params(law, speed)`` / ``limits_params(law, speed)``
    The guidance gains the fair comparison tuned for each shipped law with
    the thrusters' limits on (``amsv_blocks/data/fair_gains.json``, regime
    ``feasible``: 2.25 m/s, 300 m turns, H1/3 = 3.8 m; ``python -m
    amsv_blocks.analysis.studies.fair_comparison --tune`` writes it). The
    file keeps each law's point of its dimensionless gain space (look-ahead
    over the ship length, damping ratio); the law's record turns it into
    block gains at the scenario's cruise speed. ``limits_params`` is
    ``ACTUATOR_PARAMS`` with the law's tuned gains over it: the defaults
    of every limits-on loop. Without them ALOS and ILOS at their block
    defaults drift 24-25 m RMS off the shipped ``feasible`` scenario's path;
    with them every shipped law keeps 1.8-2.1 m (``docs/fair_comparison.md``).

Both are read-only mappings of block keys. ``Scenario.with_params(**PAPER_SECTION6)``
gives every law the keys its loop has; ``build_loop`` refuses a key its loop
lacks (``Delta`` in an ALOS loop, the TSM gains with ``heading="actuator"``).
The sea of Section 6 (H_1/3 = 3.8 m) is the scenario's ``hs_m``.
"""

from __future__ import annotations

import functools
import json
import math
import pathlib
from types import MappingProxyType

from .guidance import guidance_law
from .vessel import SUPPLY_VESSEL

__all__ = ["PAPER_SECTION6", "ACTUATOR_PARAMS", "TUNED_GAINS_FILE", "TUNED_REGIME", "TUNED_SPEED_MPS",
           "tuned_params", "limits_params"]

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

#: The fair comparison's stored tuning (``analysis.studies.fair_protocol.GAINS_FILE``).
TUNED_GAINS_FILE = pathlib.Path(__file__).resolve().parent / "data" / "fair_gains.json"
#: The regime whose tuned gains are the limits-on defaults, and its cruise speed (m/s).
TUNED_REGIME = "feasible"
TUNED_SPEED_MPS = 2.25
#: The ship length the dimensionless gains are scaled by (m): the supply vessel's.
_LENGTH_M = float(SUPPLY_VESSEL["L"])


@functools.lru_cache(maxsize=1)
def _tuned_points() -> dict:
    """Law name -> its tuned dimensionless point, from ``TUNED_GAINS_FILE`` (empty without the file)."""
    try:
        data = json.loads(TUNED_GAINS_FILE.read_text())
    except FileNotFoundError:
        return {}
    entries = data.get("regimes", {}).get(TUNED_REGIME, {})
    return {law: dict(e["dimensionless"]) for law, e in entries.items()
            if e.get("available") and e.get("heading") == "actuator" and e.get("dimensionless")}


def tuned_params(law, speed: float | None = None) -> dict:
    """The block gains the fair comparison tuned for ``law`` with the limits on, at cruise speed ``speed``.

    Parameters
    ----------
    law : str or GuidanceLaw
        A registered law or a record. A law the stored tuning does not
        hold (a user's, or one whose record's gain names differ from the
        stored point's) gets none.
    speed : float, optional
        Cruise speed (m/s) the gains are set for (``GuidanceLaw.block_gains``:
        ILOS's integral and the ESO scale with it); default
        ``TUNED_SPEED_MPS``, the speed they were tuned at.

    Returns
    -------
    dict
        Block key -> value, e.g. ``{"Delta_alos": 15.6, "gamma_alos": 2.1e-5}``.

    Raises
    ------
    ValueError
        An unknown law, or a speed that is not a positive finite number.
    """
    rec = guidance_law(law)
    u = TUNED_SPEED_MPS if speed is None else speed
    if isinstance(u, bool) or not isinstance(u, (int, float)) or not (math.isfinite(u) and u > 0.0):
        raise ValueError(f"tuned_params: speed must be a positive finite number (m/s), got {speed!r}")
    z = _tuned_points().get(rec.name)
    if not z or rec.block_gains is None or {g.name for g in rec.gains} != set(z):
        return {}
    return dict(rec.block_gains(z, float(u), _LENGTH_M))


def limits_params(law, speed: float | None = None) -> dict:
    """The defaults of a limits-on loop (``heading="actuator"``): ``ACTUATOR_PARAMS`` and the law's tuned gains.

    Parameters
    ----------
    law : str or GuidanceLaw
        The loop's law.
    speed : float, optional
        Cruise speed (m/s), see ``tuned_params``.

    Returns
    -------
    dict
        Block key -> value; the tuned gains win over ``ACTUATOR_PARAMS``.
    """
    return {**ACTUATOR_PARAMS, **tuned_params(law, speed)}
