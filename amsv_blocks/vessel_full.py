"""The 3-DOF surface vessel with full mass and damping matrices (sway-yaw coupling).

Same ship, signals and conventions as ``amsv_blocks.vessel``, without
dropping the off-diagonal terms of the source model. The matrices are those
of MSS ``VESSELS/supply.m`` (Fossen, Sagatun & Sorensen 1996, "Identification
of dynamically positioned ships", Control Engineering Practice 4(3),
369-376; MSS, github.com/cybergalactic/MSS), given there in Bis-scaled form
and scaled to SI as ``M = m Tinv^2 (T Mbis Tinv)``,
``D = m Tinv^2 (sqrt(g/L) T Dbis Tinv)`` with ``T = diag(1, 1, 1/L)``::

    M = [[m11,   0,   0],        D = [[d11,   0,   0],
         [  0, m22, m23],             [  0, d22, d23],
         [  0, m23, m33]]             [  0, d32, d33]]

    m23 = m L Mbis[1, 2]   = -3.4016e7 kg m     (Mbis[1, 2] = Mbis[2, 1] = -0.0744)
    d23 = m sqrt(g L) Dbis[1, 2] = -2.0331e6 kg m/s  (-0.0124)
    d32 = m sqrt(g L) Dbis[2, 1] = -6.7224e5 kg m/s  (-0.0041)

the diagonal entries being those of ``vessel.SUPPLY_VESSEL``. ``supply.m``
itself is the linear model ``M nu' + D nu = tau`` (dynamic positioning);
this block adds the Coriolis and centripetal matrix of rigid body plus added
mass that belongs to a symmetric ``M`` of this structure (Fossen 2011,
*Handbook of Marine Craft Hydrodynamics and Motion Control*, Section 6.5)::

    C(nu) = [[            0,        0, -(m22 v + m23 r)],
             [            0,        0,            m11 u],
             [m22 v + m23 r,   -m11 u,                0]]

    M nu' + C(nu) nu + D nu = tau + tau_d,     eta' = R(psi) (nu + nu_c)   (2), (5)

``C`` is skew-symmetric, so it does no work: with no forces and no damping
the kinetic energy ``1/2 nu^T M nu`` is conserved (tested). With
``m23 = d23 = d32 = 0`` the block is ``amsv_blocks.vessel`` exactly (the
same floating-point operations; tested).

Conventions as ``amsv_blocks.vessel``: ``u, v`` are velocities relative
to the water and a constant current enters the kinematics only;
``mass_scale`` multiplies the whole of ``M`` (the plant's inertia, Table 3);
the controllers keep their own nominal (diagonal) model,
``vessel.nominal_params()``. The source model is a linear low-speed model,
stated valid below about 3 m/s.
"""

from __future__ import annotations

import math

import numpy as np

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_finite, check_positive, merge_params
from .vessel import DEFAULT_PARAMS as _DIAGONAL
from .vessel import INPUTS, OUTPUTS, STATES, SUPPLY_VESSEL, current_body, vessel_output

__all__ = [
    "DEFAULT_PARAMS",
    "SUPPLY_COUPLING",
    "SPEC",
    "vessel_full_block",
    "vessel_full_update",
    "mass_matrix",
    "damping_matrix",
    "validate_params",
    "kinetic_energy",
]

_L, _G, _MASS = SUPPLY_VESSEL["L"], 9.8, SUPPLY_VESSEL["mass"]

#: Off-diagonal sway-yaw terms of MSS ``supply.m`` in SI (Bis values -0.0744, -0.0124, -0.0041).
SUPPLY_COUPLING = {
    "m23": _MASS * _L * -0.0744,  # kg m, -3.4016e7
    "d23": _MASS * math.sqrt(_G / _L) * _L * -0.0124,  # kg m/s, -2.0331e6
    "d32": _MASS * math.sqrt(_G / _L) * _L * -0.0041,  # kg m/s, -6.7224e5
}

DEFAULT_PARAMS = {
    **_DIAGONAL,  # m11 .. d33, mass_scale, current_speed, current_dir, as vessel.py
    "m23": SUPPLY_COUPLING["m23"],  # sway-yaw inertia coupling M[1,2] = M[2,1] (kg m)
    "d23": SUPPLY_COUPLING["d23"],  # sway force per unit yaw rate D[1,2] (kg m/s)
    "d32": SUPPLY_COUPLING["d32"],  # yaw moment per unit sway velocity D[2,1] (kg m/s)
}


def validate_params(p: dict) -> dict:
    """Check the plant parameters in place; raise ``ValueError`` naming a bad one.

    Besides the checks of ``vessel.validate_params``, ``M`` must be
    positive definite: ``m23^2 < m22 m33``.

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
    for key in ("m23", "d23", "d32", "current_dir"):
        p[key] = check_finite(key, p[key])
    p["current_speed"] = check_positive("current_speed", p["current_speed"], allow_zero=True)
    if not p["m23"] ** 2 < p["m22"] * p["m33"]:
        raise ValueError(f"parameter 'm23' = {p['m23']!r}: the mass matrix needs m23^2 < m22 m33")
    return p


@compilable
def vessel_full_update(
    t, x, u, m11, m22, m33, m23, d11, d22, d33, d23, d32, mass_scale, current_speed, current_dir
):
    """Right-hand side of ``M nu' + C(nu) nu + D nu = tau`` and the kinematics (2).

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[x, y, psi, u, v, r]``.
    u : array_like
        ``[tau_u, tau_r, tau_d0, tau_d1, tau_d2]``.
    m11, m22, m33, m23, d11, d22, d33, d23, d32, mass_scale, current_speed, current_dir : float
        Plant parameters (``DEFAULT_PARAMS``).

    Returns
    -------
    tuple of float
        ``(x', y', psi', u', v', r')``.
    """
    psi, ur, vr, r = x[2], x[3], x[4], x[5]
    tau_u, tau_r, t1, t2, t3 = u[0], u[1], u[2], u[3], u[4]
    k = mass_scale
    m11, m22, m33, m23 = k * m11, k * m22, k * m33, k * m23
    uc, vc = current_body(psi, current_speed, current_dir)
    ug, vg = ur + uc, vr + vc
    c, s = math.cos(psi), math.sin(psi)
    # Right-hand sides in the order of vessel.py's terms, the coupling terms
    # appended: with m23 = d23 = d32 = 0 they add exact zeros.
    du = (m22 * vr * r - d11 * ur + tau_u + t1 + m23 * r * r) / m11
    b2 = -m11 * ur * r - d22 * vr + t2 - d23 * r
    b3 = (m11 - m22) * ur * vr - d33 * r + tau_r + t3 - m23 * ur * r - d32 * vr
    # [[m22, m23], [m23, m33]] [v', r'] = [b2, b3] by elimination of r'.
    dv = (b2 - m23 * b3 / m33) / (m22 - m23 * m23 / m33)
    dr = (b3 - m23 * dv) / m33
    return (ug * c - vg * s, ug * s + vg * c, r, du, dv, dr)


SPEC = BlockSpec(
    name="vessel",
    states=STATES,
    inputs=INPUTS,
    outputs=OUTPUTS,
    defaults=DEFAULT_PARAMS,
    update=vessel_full_update,
    output=vessel_output,
    feedthrough={},
    validate=validate_params,
)


def vessel_full_block(params: dict | None = None, name: str = "vessel") -> Block:
    """The full-matrix 3-DOF vessel as a ``control.NonlinearIOSystem``.

    The signal contract of ``vessel.vessel_block`` (a drop-in plant).

    States
    ------
    x, y : position in the world frame (m)
    psi : heading (rad), not wrapped
    u, v : surge and sway velocity relative to the water (m/s)
    r : yaw rate (rad/s)

    Inputs
    ------
    tau_u : surge force (N)
    tau_r : yaw moment (N m)
    tau_d[0..2] : disturbance force / force / moment (N, N, N m)

    Outputs
    -------
    x, y, psi : pose (m, m, rad)
    u, v, r : velocities over ground in body axes (m/s, m/s, rad/s)
    U : speed over ground (m/s)
    beta : sideslip ``atan2(v, u)`` (rad), (1)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: the diagonal ``m11..d33`` and
        ``mass_scale``, ``current_speed``, ``current_dir`` as
        ``vessel.vessel_block``, and the couplings ``m23``, ``d23``, ``d32``.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive inertia or mass scale, a negative damping, a mass
        matrix that is not positive definite, a non-finite value or an
        unknown key; the message names it.
    """
    return make_block(SPEC, params, name)


def mass_matrix(params: dict | None = None) -> np.ndarray:
    """The plant's ``M`` (3x3, SI), ``mass_scale`` applied.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    ndarray
    """
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "vessel"))
    M = np.array([[p["m11"], 0.0, 0.0], [0.0, p["m22"], p["m23"]], [0.0, p["m23"], p["m33"]]])
    return p["mass_scale"] * M


def damping_matrix(params: dict | None = None) -> np.ndarray:
    """The plant's linear damping ``D`` (3x3, SI).

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    ndarray
    """
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "vessel"))
    return np.array([[p["d11"], 0.0, 0.0], [0.0, p["d22"], p["d23"]], [0.0, p["d32"], p["d33"]]])


def kinetic_energy(u, v, r, params: dict | None = None):
    """Kinetic energy ``1/2 nu^T M nu`` of the plant (J), ``nu = (u, v, r)``.

    Parameters
    ----------
    u, v, r : float or array_like
        Velocities relative to the water (m/s, m/s, rad/s).
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    float or ndarray
    """
    M = mass_matrix(params)
    nu = np.stack(np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (u, v, r))))
    return 0.5 * np.einsum("i...,ij,j...->...", nu, M, nu)
