"""The 3-DOF surface vessel: kinematics (2) and diagonal dynamics (5).

The ship is Fossen's supply vessel (L = 76.2 m, m = 6000 t), the model of
MSS ``VESSELS/supply.m`` and the Python Vehicle Simulator's ``supply.py``
(Fossen, Sagatun & Sorensen 1996, "Identification of dynamically positioned
ships", Control Engineering Practice 4(3)). Those files give the mass and
damping matrices in Bis-scaled (nondimensional) form; this module keeps their
diagonals and scales them back to SI with the Bis system
(mass ``m``, length ``L``, time ``sqrt(L/g)``)::

    M = m  * diag(1, 1, L^2) * Mbis_diag
    D = m * sqrt(g/L) * diag(1, 1, L^2) * Dbis_diag

with ``Mbis_diag = (1.1274, 1.8902, 0.1278)`` and
``Dbis_diag = (0.0358, 0.1183, 0.0308)``, ``g = 9.8 m/s^2`` as in the source.
The off-diagonal sway-yaw couplings (-0.0744 in Mbis; -0.0124, -0.0041 in
Dbis) are dropped, as the paper's diagonal model (5) requires;
``amsv_blocks.vessel_full`` keeps them (same signals, a drop-in plant).

The source model is a *linear low-speed* (dynamic positioning) model, stated
valid below about 3 m/s; the paper uses it at transit speed, and so does this
project's scenario, with that caveat.
"""

from __future__ import annotations

import math

import numpy as np

from ._factory import Block, BlockSpec, bind, compilable, make_block
from .utils import check_finite, check_positive, merge_params

__all__ = [
    "DEFAULT_PARAMS",
    "SUPPLY_VESSEL",
    "SPEC",
    "vessel_block",
    "vessel_update",
    "vessel_output",
    "current_body",
    "vessel_rhs",
    "validate_params",
    "nominal_params",
    "kinetic_energy",
]

#: Bis-scaling constants of MSS ``supply.m``.
_L = 76.2  # ship length (m)
_G = 9.8  # gravity used by the source (m/s^2)
_MASS = 6000e3  # mass (kg)
_MBIS = (1.1274, 1.8902, 0.1278)  # diagonal of Mbis (-)
_DBIS = (0.0358, 0.1183, 0.0308)  # diagonal of Dbis (-)
_BIS_L2 = (1.0, 1.0, _L**2)  # diag(Tinv)^2: yaw row/column carry L^2

SUPPLY_VESSEL = {
    "L": _L,  # m
    "mass": _MASS,  # kg
    "m11": _MASS * _BIS_L2[0] * _MBIS[0],  # kg, 6.7644e6
    "m22": _MASS * _BIS_L2[1] * _MBIS[1],  # kg, 1.13412e7
    "m33": _MASS * _BIS_L2[2] * _MBIS[2],  # kg m^2, 4.4524e9
    "d11": _MASS * math.sqrt(_G / _L) * _BIS_L2[0] * _DBIS[0],  # kg/s, 7.703e4
    "d22": _MASS * math.sqrt(_G / _L) * _BIS_L2[1] * _DBIS[1],  # kg/s, 2.5455e5
    "d33": _MASS * math.sqrt(_G / _L) * _BIS_L2[2] * _DBIS[2],  # kg m^2/s, 3.848e8
}

DEFAULT_PARAMS = {
    "m11": SUPPLY_VESSEL["m11"],  # surge inertia incl. added mass (kg)
    "m22": SUPPLY_VESSEL["m22"],  # sway inertia incl. added mass (kg)
    "m33": SUPPLY_VESSEL["m33"],  # yaw inertia incl. added inertia (kg m^2)
    "d11": SUPPLY_VESSEL["d11"],  # linear surge damping (kg/s)
    "d22": SUPPLY_VESSEL["d22"],  # linear sway damping (kg/s)
    "d33": SUPPLY_VESSEL["d33"],  # linear yaw damping (kg m^2/s)
    "mass_scale": 1.0,  # plant inertia factor (Table 3: 5/6, 1, 7/6) (-)
    "current_speed": 0.0,  # ocean current speed over ground (m/s)
    "current_dir": 0.0,  # direction the current flows towards, world frame (rad)
}

STATES = ("x", "y", "psi", "u", "v", "r")
INPUTS = ("tau_u", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]")
OUTPUTS = ("x", "y", "psi", "u", "v", "r", "U", "beta")


def nominal_params(mass_scale: float = 1.0) -> dict:
    """The controllers' nominal model, keys ``m11_nom`` ... ``d33_nom`` (SI).

    Parameters
    ----------
    mass_scale : float
        Factor on the nominal inertias (1 for the paper's controllers).

    Returns
    -------
    dict
        ``{"m11_nom": ..., ..., "d33_nom": ...}``.
    """
    s = check_positive("mass_scale", mass_scale)
    out = {}
    for key in ("m11", "m22", "m33", "d11", "d22", "d33"):
        factor = s if key.startswith("m") else 1.0
        out[f"{key}_nom"] = SUPPLY_VESSEL[key] * factor
    return out


@compilable
def current_body(psi, current_speed, current_dir):
    """Current velocity in body axes, ``nu_c = R(psi)^T V_c [cos, sin]`` (m/s).

    Parameters
    ----------
    psi : float
        Heading (rad).
    current_speed, current_dir : float
        Current speed (m/s) and the direction it flows towards (rad).

    Returns
    -------
    tuple of float
        ``(u_c, v_c)``.
    """
    if current_speed == 0.0:
        return 0.0, 0.0
    ang = current_dir - psi
    return current_speed * math.cos(ang), current_speed * math.sin(ang)


def validate_params(p: dict) -> dict:
    """Check the plant parameters in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    for key in ("m11", "m22", "m33", "d11", "d22", "d33", "mass_scale"):
        p[key] = check_positive(key, p[key], allow_zero=key.startswith("d"))
    p["current_speed"] = check_positive("current_speed", p["current_speed"], allow_zero=True)
    p["current_dir"] = check_finite("current_dir", p["current_dir"])
    return p


@compilable
def vessel_update(t, x, u, m11, m22, m33, d11, d22, d33, mass_scale, current_speed, current_dir):
    """Right-hand side of (2) and (5).

    The states ``u, v`` are velocities relative to the water (equal to the
    velocities over ground when there is no current): the hydrodynamic
    damping and added mass act on the relative motion, and a constant
    irrotational current enters only through the kinematics
    ``eta' = R(psi) (nu_r + nu_c)``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[x, y, psi, u, v, r]``.
    u : array_like
        ``[tau_u, tau_r, tau_d0, tau_d1, tau_d2]``.
    m11, m22, m33, d11, d22, d33, mass_scale, current_speed, current_dir : float
        Plant parameters (``DEFAULT_PARAMS``).

    Returns
    -------
    tuple of float
        ``(x', y', psi', u', v', r')``.
    """
    psi, ur, vr, r = x[2], x[3], x[4], x[5]
    tau_u, tau_r, t1, t2, t3 = u[0], u[1], u[2], u[3], u[4]
    k = mass_scale
    m11, m22, m33 = k * m11, k * m22, k * m33
    uc, vc = current_body(psi, current_speed, current_dir)
    ug, vg = ur + uc, vr + vc
    c, s = math.cos(psi), math.sin(psi)
    # (5): the Coriolis/centripetal terms m22 v r, -m11 u r, (m11 - m22) u v
    # do no work (they cancel in d/dt of the kinetic energy).
    du = (m22 * vr * r - d11 * ur + tau_u + t1) / m11
    dv = (-m11 * ur * r - d22 * vr + t2) / m22
    dr = ((m11 - m22) * ur * vr - d33 * r + tau_r + t3) / m33
    return (ug * c - vg * s, ug * s + vg * c, r, du, dv, dr)


@compilable
def vessel_output(t, x, u, current_speed, current_dir):
    """Pose, velocities over ground, speed ``U`` and sideslip ``beta`` (1): states only.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[x, y, psi, u, v, r]``.
    u : array_like
        Inputs, unused.
    current_speed, current_dir : float
        The current (m/s, rad).

    Returns
    -------
    tuple of float
        ``(x, y, psi, u, v, r, U, beta)``.
    """
    uc, vc = current_body(x[2], current_speed, current_dir)
    ug, vg = x[3] + uc, x[4] + vc
    return (x[0], x[1], x[2], ug, vg, x[5], math.hypot(ug, vg), math.atan2(vg, ug))


SPEC = BlockSpec(
    name="vessel",
    states=STATES,
    inputs=INPUTS,
    outputs=OUTPUTS,
    defaults=DEFAULT_PARAMS,
    update=vessel_update,
    output=vessel_output,
    feedthrough={},
    validate=validate_params,
)

_vessel_rhs = bind(vessel_update)


def vessel_rhs(t, x, u, params: dict):
    """``vessel_update`` with its parameters from a dict (python-control's form).

    Parameters
    ----------
    t : float
        Time (s).
    x, u : array_like
        State and input.
    params : dict
        At least the keys of ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
        The state derivative.
    """
    return _vessel_rhs(t, x, u, params)


def vessel_block(params: dict | None = None, name: str = "vessel") -> Block:
    """The 3-DOF vessel as a ``control.NonlinearIOSystem``.

    Kinematics (2) and dynamics (5) of the paper (EQUATIONS.md, "Vessel"),
    with the supply-vessel data of ``SUPPLY_VESSEL``.

    States
    ------
    x, y : position in the world frame (m)
    psi : heading (rad), not wrapped (it is integrated)
    u, v : surge and sway velocity relative to the water (m/s)
    r : yaw rate (rad/s)

    Inputs
    ------
    tau_u : surge force (N)
    tau_r : yaw moment (N m)
    tau_d[0..2] : disturbance force / force / moment ``tau_1..3`` (N, N, N m)

    Outputs
    -------
    x, y, psi : pose (m, m, rad)
    u, v, r : velocities over ground in body axes (m/s, m/s, rad/s)
    U : speed over ground ``sqrt(u^2 + v^2)`` (m/s)
    beta : sideslip (crab) angle ``atan2(v, u)`` (rad), (1)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: the *true* plant values
        ``m11..d33``, ``mass_scale`` (multiplies ``m11, m22, m33``; the
        controllers keep their nominal values, see ``nominal_params``), and
        an optional constant current ``current_speed`` / ``current_dir``.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive inertia or mass scale, a negative damping, a
        non-finite value, or an unknown key; the message names it.
    """
    return make_block(SPEC, params, name)


def kinetic_energy(u, v, r, params: dict | None = None):
    """Kinetic energy ``1/2 (m11 u^2 + m22 v^2 + m33 r^2)`` of the plant (J).

    Parameters
    ----------
    u, v, r : float or array_like
        Velocities relative to the water (m/s, m/s, rad/s).
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    float or ndarray
        The energy (J).
    """
    p = merge_params(DEFAULT_PARAMS, params, "vessel")
    k = p["mass_scale"]
    u, v, r = np.asarray(u), np.asarray(v), np.asarray(r)
    return 0.5 * k * (p["m11"] * u**2 + p["m22"] * v**2 + p["m33"] * r**2)
