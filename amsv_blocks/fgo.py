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

``tau_u``, ``tau_r`` are the forces the thrusters *apply* (the loop's
actuator block, ``docs/actuators.md``): then (47) does not contain the
control at all and a saturated thruster cannot wind the integrals up.

Error dynamics (47), same structure as the ESO's (15): with
``xi = lambda4 I1 - d1``, ``e_u' = -lambda3 sig^rho3(e_u) - xi``,
``xi' = lambda4 sig^rho3(e_u) - d1'``. With ``rho3 -> 1`` the error
polynomial is ``s^2 + lambda3 s + lambda4 = (s + 5)^2`` for the paper's
gains: critically damped at 5 rad/s, a sensible per-unit-inertia design,
which supports the reading.

Defaults: the paper's Section 6 gains; the nominal model of
``amsv_blocks.vessel.nominal_params()``. ``eps_fgo`` (default 0, exact)
smooths both ``sig`` terms (``utils.sig_s``); linearisation uses 1e-3.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_in_interval, check_positive, sig_s
from .vessel import nominal_params

__all__ = ["DEFAULT_PARAMS", "SPEC", "fgo_block", "fgo_update", "fgo_output", "validate_params"]

DEFAULT_PARAMS = {
    "lambda3": 10.0,  # surge FGO proportional gain (1/s * (m/s)^(1-rho3))
    "lambda4": 25.0,  # surge FGO integral gain (1/s^2 * (m/s)^(1-rho3))
    "lambda5": 10.0,  # yaw FGO proportional gain (1/s * (rad/s)^(1-rho4))
    "lambda6": 25.0,  # yaw FGO integral gain (1/s^2 * (rad/s)^(1-rho4))
    "rho3": 0.9,  # surge FGO exponent, 0 < rho3 < 1 (-)
    "rho4": 0.9,  # yaw FGO exponent, 0 < rho4 < 1 (-)
    "eps_fgo": 0.0,  # smoothing width of sig^rho3, sig^rho4 (m/s, rad/s); 0 = exact (simulation)
    **nominal_params(),  # m11_nom, m22_nom, m33_nom (kg, kg m^2), d11_nom .. d33_nom (kg/s, kg m^2/s)
}

_NOMINAL_USED = ("m11_nom", "m22_nom", "m33_nom", "d11_nom", "d33_nom")


def validate_params(p: dict) -> dict:
    """Check the FGO gains and nominal model in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    for key in ("lambda3", "lambda4", "lambda5", "lambda6"):
        p[key] = check_positive(key, p[key])
    p["rho3"] = check_in_interval("rho3", p["rho3"], 0.0, 1.0)
    p["rho4"] = check_in_interval("rho4", p["rho4"], 0.0, 1.0)
    p["eps_fgo"] = check_positive("eps_fgo", p["eps_fgo"], allow_zero=True)
    for key in _NOMINAL_USED:
        p[key] = check_positive(key, p[key], allow_zero=key.startswith("d"))
    return p


@compilable
def fgo_update(t, x, u, lambda3, lambda4, lambda5, lambda6, rho3, rho4, eps_fgo, m11_nom, m22_nom, m33_nom, d11_nom, d33_nom):
    """Right-hand side ``(uh', rh', I1', I3')`` of (45)-(46), per unit inertia.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[uh, rh, I1, I3]``.
    u : array_like
        ``[U, beta_hat, r, tau_u, tau_r]``.
    lambda3, lambda4, lambda5, lambda6, rho3, rho4 : float
        The gains of (46).
    eps_fgo : float
        Smoothing width of the ``sig`` terms (0 = exact).
    m11_nom, m22_nom, m33_nom, d11_nom, d33_nom : float
        The nominal model.

    Returns
    -------
    tuple of float
    """
    uh, rh, i1, i3 = x[0], x[1], x[2], x[3]
    speed, beta_hat, r, tau_u, tau_r = u[0], u[1], u[2], u[3], u[4]
    su = speed * math.cos(beta_hat)
    sv = speed * math.sin(beta_hat)
    cu = sig_s(su - uh, rho3, eps_fgo)
    cr = sig_s(r - rh, rho4, eps_fgo)
    d1_hat = lambda3 * cu + lambda4 * i1
    d3_hat = lambda5 * cr + lambda6 * i3
    duh = (m22_nom * sv * r - d11_nom * su + tau_u) / m11_nom + d1_hat
    drh = ((m11_nom - m22_nom) * su * sv - d33_nom * r + tau_r) / m33_nom + d3_hat
    return (duh, drh, cu, cr)


@compilable
def fgo_output(t, x, u, lambda3, lambda4, lambda5, lambda6, rho3, rho4, eps_fgo, m11_nom, m33_nom):
    """Outputs ``(tau1_hat, tau3_hat) = (m11 d1_hat, m33 d3_hat)`` of (46) (N, N m).

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[uh, rh, I1, I3]``.
    u : array_like
        ``[U, beta_hat, r, tau_u, tau_r]``.
    lambda3, lambda4, lambda5, lambda6, rho3, rho4, eps_fgo : float
        The gains of (46) and the smoothing width.
    m11_nom, m33_nom : float
        Nominal inertias.

    Returns
    -------
    tuple of float
    """
    su = u[0] * math.cos(u[1])
    d1_hat = lambda3 * sig_s(su - x[0], rho3, eps_fgo) + lambda4 * x[2]
    d3_hat = lambda5 * sig_s(u[2] - x[1], rho4, eps_fgo) + lambda6 * x[3]
    return (m11_nom * d1_hat, m33_nom * d3_hat)


SPEC = BlockSpec(
    name="fgo",
    states=("uh", "rh", "I1", "I3"),
    inputs=("U", "beta_hat", "r", "tau_u", "tau_r"),
    outputs=("tau1_hat", "tau3_hat"),
    defaults=DEFAULT_PARAMS,
    update=fgo_update,
    output=fgo_output,
    feedthrough={"tau1_hat": ("U", "beta_hat"), "tau3_hat": ("r",)},
    validate=validate_params,
    smoothing={"eps_fgo": 1e-3},  # m/s and rad/s: the velocity errors of the steady runs stay below it
)


def fgo_block(params: dict | None = None, name: str = "fgo") -> Block:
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
    tau_u : applied surge force (N): the actuator's output, not the command
    tau_r : applied yaw moment (N m): fed the command instead, a saturated
        thruster's unapplied part would look like a disturbance and wind the
        estimate up (``docs/actuators.md``)

    Outputs
    -------
    tau1_hat : surge disturbance estimate ``m11_nom d1_hat`` (N)
    tau3_hat : yaw disturbance estimate ``m33_nom d3_hat`` (N m)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: ``lambda3..lambda6``, ``rho3``,
        ``rho4``, ``eps_fgo`` and the nominal model ``m11_nom ... d33_nom``.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive gain or inertia, a negative damping, ``rho3`` or
        ``rho4`` outside (0, 1), or an unknown key; the message names it.
    """
    return make_block(SPEC, params, name)
