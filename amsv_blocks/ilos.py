"""Integral line-of-sight (ILOS) guidance, the second baseline.

Borhaug, Pavlov & Pettersen (2008), "Integral LOS control for path
following of underactuated marine surface vessels in the presence of
constant ocean currents", Proc. 47th IEEE CDC, 4984-4991::

    psi_los = gamma_p - atan((y_e + sigma y_int) / Delta)
    y_int'  = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)

The integral ``y_int`` (s) is scaled by ``Delta / (Delta^2 + (.)^2)`` so it
winds up slowly when the ship is far from the path (the paper's
anti-windup argument). MSS's ``ILOSpsi.m`` implements the same law in
discrete time (its ``kappa`` is ``sigma``).

For a uniform interface with the other guidance blocks the integral action
is also reported as the equivalent crab angle it compensates,

    beta_hat = atan((y_e + sigma y_int) / Delta) - atan(y_e / Delta),

so that ``psi_los = gamma_p - atan(y_e / Delta) - beta_hat`` exactly as in
(34) and ALOS; on the path (``y_e = 0``) it is ``atan(sigma y_int / Delta)``.
The input ``U`` is part of that uniform interface; the 2008 law does not
use it.

Sign conventions are those of (34): ``y_e > 0`` to the left of the path.

Defaults (not in the paper, which gives no ILOS gains):

* ``Delta_ilos = 381 m``: the FT-LOS look-ahead (5 L), so that the
  comparison changes only the guidance law.
* ``sigma_ilos = 1.5 m/s``: linearising about ``y_e = 0`` with a constant
  crab angle gives ``y_e'' + (U / Delta) y_e' + (U sigma / Delta^2) y_e = 0``,
  damping ``zeta = sqrt(U / sigma) / 2``; ``sigma = U / (4 zeta^2)`` with
  ``zeta = 1/sqrt(2)`` at a 3 m/s cruise speed gives 1.5 m/s. (The 2008
  paper requires ``sigma > 0`` and a look-ahead large enough against the
  current; 381 m is ample.)
"""

from __future__ import annotations

import math

import control as ct

from .utils import check_positive, merge_params, wrap_angle

__all__ = ["DEFAULT_PARAMS", "ilos_block", "ilos_rhs", "validate_params"]

DEFAULT_PARAMS = {
    "Delta_ilos": 381.0,  # ILOS look-ahead distance (m)
    "sigma_ilos": 1.5,  # ILOS integral gain (m/s)
}

_STATES = ["y_int"]
_INPUTS = ["y_e", "gamma_p", "U"]
_OUTPUTS = ["psi_los", "beta_hat"]


def validate_params(p: dict) -> dict:
    """Check the ILOS gains in place; raise ``ValueError`` naming a bad one."""
    p["Delta_ilos"] = check_positive("Delta_ilos", p["Delta_ilos"])
    p["sigma_ilos"] = check_positive("sigma_ilos", p["sigma_ilos"])
    return p


def ilos_rhs(t, x, u, params):
    """Right-hand side ``[y_int']`` of the ILOS integral law."""
    y_e = u[0]
    delta = params["Delta_ilos"]
    arg = y_e + params["sigma_ilos"] * x[0]
    return [delta * y_e / (delta * delta + arg * arg)]


def _ilos_output(t, x, u, params):
    y_e = u[0]
    delta = params["Delta_ilos"]
    full = math.atan((y_e + params["sigma_ilos"] * x[0]) / delta)
    psi_los = wrap_angle(u[1] - full)
    return [psi_los, full - math.atan(y_e / delta)]


def ilos_block(params: dict | None = None, name: str = "ilos") -> ct.NonlinearIOSystem:
    """ILOS guidance as a ``control.NonlinearIOSystem``.

    States
    ------
    y_int : integral state (s)

    Inputs
    ------
    y_e : cross-track error (m)
    gamma_p : path tangent angle (rad)
    U : speed over ground (m/s), unused by the law

    Outputs
    -------
    psi_los : heading command (rad), wrapped to ``(-pi, pi]``
    beta_hat : equivalent crab angle of the integral action (rad)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``Delta_ilos``, ``sigma_ilos``).
    name : str
        System name.

    Raises
    ------
    ValueError
        A non-positive look-ahead or gain, or an unknown key.
    """
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "ilos"))
    return ct.nlsys(
        ilos_rhs,
        _ilos_output,
        inputs=list(_INPUTS),
        outputs=list(_OUTPUTS),
        states=list(_STATES),
        name=name,
        params=p,
    )
