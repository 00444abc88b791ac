"""Finite-time generalised disturbance observer (FGO) for surge and yaw, (45)-(46).

The paper's auxiliary dynamics (45) and estimates (46) are written in
forces (N, N m). Its gains (``lambda3 = lambda5 = 10``,
``lambda4 = lambda6 = 25``, ``rho3 = rho4 = 0.9``) cannot be meant for
errors of a 6000-tonne ship expressed in newtons (``m11 (u - uh)`` of
1 mm/s is 6.8e3 N s), so, as EQUATIONS.md prescribes, this block runs the
observer *per unit of inertia*: it estimates the disturbance accelerations
``d1 = tau_1 / m11`` (m/s^2) and ``d3 = tau_3 / m33`` (rad/s^2) from the
velocity errors ``e_u = u - uh`` (m/s), ``e_r = r - rh`` (rad/s)::

    uh' = (m22 v r - d11 u + tau_u) / m11 + d1_hat                      (45)
    rh' = ((m11 - m22) u v - d33 r + tau_r) / m33 + d3_hat

    d1_hat = lambda3 sig^rho3(u - uh) + lambda4 I1,   I1' = sig^rho3(u - uh)   (46)
    d3_hat = lambda5 sig^rho4(r - rh) + lambda6 I3,   I3' = sig^rho4(r - rh)

    tau1_hat = m11 d1_hat,   tau3_hat = m33 d3_hat    (outputs, N and N m)

All model values are the controllers' *nominal* ones (``m11_nom`` ...);
the difference between the true and the nominal model is part of the
estimated total disturbance. As the paper says, the sway velocity is not
measured: ``u = U cos(beta_hat)``, ``v = U sin(beta_hat)``.

Error dynamics (47), same structure as the ESO's (15): with
``xi = lambda4 I1 - d1``, ``e_u' = -lambda3 sig^rho3(e_u) - xi``,
``xi' = lambda4 sig^rho3(e_u) - d1'``. With ``rho3 -> 1`` the error
polynomial is ``s^2 + lambda3 s + lambda4 = (s + 5)^2`` for the paper's
gains: critically damped at 5 rad/s, a sensible per-unit-inertia design,
which supports the reading.

Defaults: the paper's Section 6 gains; the nominal model of
``amsv_blocks.vessel.nominal_params()``.
"""

from __future__ import annotations

import math

import control as ct

from .utils import check_in_interval, check_positive, merge_params, sig
from .vessel import nominal_params

__all__ = ["DEFAULT_PARAMS", "fgo_block", "fgo_rhs", "validate_params"]

DEFAULT_PARAMS = {
    "lambda3": 10.0,  # surge FGO proportional gain (1/s * (m/s)^(1-rho3))
    "lambda4": 25.0,  # surge FGO integral gain (1/s^2 * (m/s)^(1-rho3))
    "lambda5": 10.0,  # yaw FGO proportional gain (1/s * (rad/s)^(1-rho4))
    "lambda6": 25.0,  # yaw FGO integral gain (1/s^2 * (rad/s)^(1-rho4))
    "rho3": 0.9,  # surge FGO exponent, 0 < rho3 < 1 (-)
    "rho4": 0.9,  # yaw FGO exponent, 0 < rho4 < 1 (-)
    **nominal_params(),  # m11_nom, m22_nom, m33_nom (kg, kg m^2), d11_nom .. d33_nom (kg/s, kg m^2/s)
}

_STATES = ["uh", "rh", "I1", "I3"]
_INPUTS = ["U", "beta_hat", "r", "tau_u", "tau_r"]
_OUTPUTS = ["tau1_hat", "tau3_hat"]
_NOMINAL_USED = ("m11_nom", "m22_nom", "m33_nom", "d11_nom", "d33_nom")


def validate_params(p: dict) -> dict:
    """Check the FGO gains and nominal model in place; raise ``ValueError`` naming a bad one."""
    for key in ("lambda3", "lambda4", "lambda5", "lambda6"):
        p[key] = check_positive(key, p[key])
    p["rho3"] = check_in_interval("rho3", p["rho3"], 0.0, 1.0)
    p["rho4"] = check_in_interval("rho4", p["rho4"], 0.0, 1.0)
    for key in _NOMINAL_USED:
        p[key] = check_positive(key, p[key], allow_zero=key.startswith("d"))
    return p


def fgo_rhs(t, x, u, params):
    """Right-hand side ``[uh', rh', I1', I3']`` of (45)-(46), per unit inertia."""
    uh, rh, i1, i3 = x[0], x[1], x[2], x[3]
    speed, beta_hat, r, tau_u, tau_r = u[0], u[1], u[2], u[3], u[4]
    su = speed * math.cos(beta_hat)
    sv = speed * math.sin(beta_hat)
    m11, m22, m33 = params["m11_nom"], params["m22_nom"], params["m33_nom"]
    cu = sig(su - uh, params["rho3"])
    cr = sig(r - rh, params["rho4"])
    d1_hat = params["lambda3"] * cu + params["lambda4"] * i1
    d3_hat = params["lambda5"] * cr + params["lambda6"] * i3
    duh = (m22 * sv * r - params["d11_nom"] * su + tau_u) / m11 + d1_hat
    drh = ((m11 - m22) * su * sv - params["d33_nom"] * r + tau_r) / m33 + d3_hat
    return [duh, drh, cu, cr]


def _fgo_output(t, x, u, params):
    su = u[0] * math.cos(u[1])
    d1_hat = params["lambda3"] * sig(su - x[0], params["rho3"]) + params["lambda4"] * x[2]
    d3_hat = params["lambda5"] * sig(u[2] - x[1], params["rho4"]) + params["lambda6"] * x[3]
    return [params["m11_nom"] * d1_hat, params["m33_nom"] * d3_hat]


def fgo_block(params: dict | None = None, name: str = "fgo") -> ct.NonlinearIOSystem:
    """Surge and yaw FGO (45)-(46) as a ``control.NonlinearIOSystem``.

    States
    ------
    uh : auxiliary surge velocity (m/s)
    rh : auxiliary yaw rate (rad/s)
    I1 : integral of ``sig^rho3(u - uh)`` ((m/s)^rho3 s)
    I3 : integral of ``sig^rho4(r - rh)`` ((rad/s)^rho4 s)

    Inputs
    ------
    U : speed over ground (m/s)
    beta_hat : sideslip estimate (rad); ``u = U cos(beta_hat)``, ``v = U sin(beta_hat)``
    r : yaw rate (rad/s)
    tau_u : commanded surge force (N)
    tau_r : commanded yaw moment (N m)

    Outputs
    -------
    tau1_hat : surge disturbance estimate ``m11_nom d1_hat`` (N)
    tau3_hat : yaw disturbance estimate ``m33_nom d3_hat`` (N m)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: ``lambda3..lambda6``, ``rho3``,
        ``rho4`` and the nominal model ``m11_nom ... d33_nom``.
    name : str
        System name.

    Raises
    ------
    ValueError
        A non-positive gain or inertia, a negative damping, ``rho3`` or
        ``rho4`` outside (0, 1), or an unknown key; the message names it.
    """
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "fgo"))
    return ct.nlsys(
        fgo_rhs,
        _fgo_output,
        inputs=list(_INPUTS),
        outputs=list(_OUTPUTS),
        states=list(_STATES),
        name=name,
        params=p,
    )
