"""Finite-time surge controller, (48).

    tau_u = -m22 v r + d11 u + m11 u_ref' - m11 k2 sig^rho5(u_tilde)
            - k3 sgn(u_tilde) - tau1_hat                                (48)

with ``u_tilde = u - u_ref``, ``u = U cos(beta_hat)``, ``v = U sin(beta_hat)``
(the sway velocity is not measured) and the nominal model (``m11_nom``,
``m22_nom``, ``d11_nom``). Substituted into the surge dynamics (5) it leaves
``u_tilde' = -k2 sig^rho5(u_tilde) - (k3 sgn(u_tilde) - (tau_1 - tau1_hat)) / m11``:
finite-time convergence once ``k3`` exceeds the FGO's residual error.

``u_ref`` is a cruise-speed reference (EQUATIONS.md, note on (35)): the
paper's ``u_d`` of (35) drives the path point, not the ship.

Gains and units follow EQUATIONS.md: ``k2`` multiplies ``m11`` (per unit
inertia, 1/s); ``k3`` is a force (N). Defaults:

* ``k2 = 20``, ``k3 = 0.2``: the paper's Section 6. ``k3 = 0.2 N`` is
  negligible for a 6000-tonne ship; read per unit inertia (0.2 m/s^2 times
  ``m11``) it would switch 1.35 MN at every sign change of ``u_tilde``,
  beyond the thrusters (below). The literal reading is kept.
* ``rho5 = 0.9`` (not in the paper; ``0 < rho5 < 1``): the same exponent as
  the paper's FGO (``rho3 = rho4 = 0.9``). Close to 1 keeps the local gain
  ``k2 |u_tilde|^(rho5 - 1)`` moderate (4x ``k2`` at 1e-6 m/s), so the
  loop stays well-conditioned for fixed-step integration, while the
  convergence is still finite-time.
* no limit of its own: the output is the *commanded* force ``tau_u_c`` of
  the loop; the thrusters' limit lives in the actuator block
  (``amsv_blocks.actuator``, ``build_loop(..., actuator_limits=True)``).
  ``SUPPLY_TAU_U_MAX`` is the actuator's constant: the supply vessel's two
  main propellers (Python Vehicle Simulator ``supply.py``, Fossen 2021,
  Ch. 11.2), ``2 * 17.6 * 160^2 = 9.0e5 N`` (the steady drag at 3 m/s is
  ``d11 * 3 = 2.3e5 N``).
* ``eps_surge = 0`` (exact): the smoothing width of ``sig^rho5`` and ``sgn``
  (``utils.sig_s``, ``sgn`` as ``sig^0``); linearisation uses 1e-3 m/s.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .actuator import SUPPLY_TAU_U_MAX
from .utils import check_in_interval, check_positive, sig_s
from .vessel import nominal_params

__all__ = [
    "DEFAULT_PARAMS",
    "SUPPLY_TAU_U_MAX",
    "SPEC",
    "surge_block",
    "surge_force",
    "surge_output",
    "validate_params",
]

_NOMINAL = nominal_params()

DEFAULT_PARAMS = {
    "k2": 20.0,  # surge fractional-power gain, per unit inertia (1/s * (m/s)^(1-rho5))
    "k3": 0.2,  # surge switching gain (N)
    "rho5": 0.9,  # surge exponent, 0 < rho5 < 1 (-)
    "eps_surge": 0.0,  # smoothing width of sig^rho5 and sgn of u_tilde (m/s); 0 = exact (simulation)
    "m11_nom": _NOMINAL["m11_nom"],  # nominal surge inertia (kg)
    "m22_nom": _NOMINAL["m22_nom"],  # nominal sway inertia (kg)
    "d11_nom": _NOMINAL["d11_nom"],  # nominal surge damping (kg/s)
}


def validate_params(p: dict) -> dict:
    """Check the surge gains in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["k2"] = check_positive("k2", p["k2"])
    p["k3"] = check_positive("k3", p["k3"])
    p["rho5"] = check_in_interval("rho5", p["rho5"], 0.0, 1.0)
    p["eps_surge"] = check_positive("eps_surge", p["eps_surge"], allow_zero=True)
    p["m11_nom"] = check_positive("m11_nom", p["m11_nom"])
    p["m22_nom"] = check_positive("m22_nom", p["m22_nom"])
    p["d11_nom"] = check_positive("d11_nom", p["d11_nom"], allow_zero=True)
    return p


@compilable
def surge_force(speed, beta_hat, r, u_ref, u_ref_dot, tau1_hat, k2, k3, rho5, eps_surge, m11_nom, m22_nom, d11_nom):
    """The surge force (48), the command (unclipped) (N).

    Parameters
    ----------
    speed, beta_hat, r : float
        ``U`` (m/s), ``beta_hat`` (rad), yaw rate (rad/s).
    u_ref, u_ref_dot : float
        Speed reference (m/s) and its rate (m/s^2).
    tau1_hat : float
        FGO surge disturbance estimate (N).
    k2, k3, rho5, eps_surge, m11_nom, m22_nom, d11_nom : float
        See ``DEFAULT_PARAMS`` (``surge_force(..., **params)``).

    Returns
    -------
    float
        ``tau_u`` (N).
    """
    su = speed * math.cos(beta_hat)
    sv = speed * math.sin(beta_hat)
    u_tilde = su - u_ref
    tau = (
        -m22_nom * sv * r
        + d11_nom * su
        + m11_nom * u_ref_dot
        - m11_nom * k2 * sig_s(u_tilde, rho5, eps_surge)
        - k3 * sig_s(u_tilde, 0.0, eps_surge)  # sgn, sgn(0) = 0
        - tau1_hat
    )
    return tau


@compilable
def surge_output(t, x, u, k2, k3, rho5, eps_surge, m11_nom, m22_nom, d11_nom):
    """Output ``(tau_u,)`` of (48) from ``u = [U, beta_hat, r, u_ref, u_ref_dot, tau1_hat]``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[U, beta_hat, r, u_ref, u_ref_dot, tau1_hat]``.
    k2, k3, rho5, eps_surge, m11_nom, m22_nom, d11_nom : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    return (surge_force(u[0], u[1], u[2], u[3], u[4], u[5], k2, k3, rho5, eps_surge, m11_nom, m22_nom, d11_nom),)


SPEC = BlockSpec(
    name="surge",
    states=(),
    inputs=("U", "beta_hat", "r", "u_ref", "u_ref_dot", "tau1_hat"),
    outputs=("tau_u",),
    defaults=DEFAULT_PARAMS,
    output=surge_output,
    feedthrough={"tau_u": ("U", "beta_hat", "r", "u_ref", "u_ref_dot", "tau1_hat")},
    validate=validate_params,
    smoothing={"eps_surge": 1e-3},  # m/s: the steady surge error stays below it
)


def surge_block(params: dict | None = None, name: str = "surge") -> Block:
    """Finite-time surge controller (48) as a static ``control.NonlinearIOSystem``.

    Inputs
    ------
    U : speed over ground (m/s)
    beta_hat : sideslip estimate (rad)
    r : yaw rate (rad/s)
    u_ref : surge speed reference (m/s)
    u_ref_dot : its time derivative (m/s^2)
    tau1_hat : surge disturbance estimate of the FGO (N)

    Outputs
    -------
    tau_u : surge force command (N), the loop's ``tau_u_c`` (to the actuator)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: ``k2``, ``k3``, ``rho5``,
        ``eps_surge`` and the nominal model.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive gain, ``rho5`` outside (0, 1), or an unknown key; the message names the parameter.
    """
    return make_block(SPEC, params, name)
