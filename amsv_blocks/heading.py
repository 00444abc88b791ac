"""Terminal sliding-mode (TSM) heading controller, (49)-(50).

Sliding surface (49) and control law (50), with ``psi_tilde = wrap(psi - psi_d)``,
``r_tilde = r - psi_d'``, ``alpha = p1 / q1`` (odd ``p1 < q1``)::

    s_psi = r_tilde + a psi_tilde + b phi(psi_tilde)                     (49)

    tau_r = -(m11 - m22) u v + d33 r + m33 psi_d''
            - m33 (a r_tilde + b phi'(psi_tilde) r_tilde)
            - m33 k4 sig^rho6(s_psi) - k5 sgn(s_psi) - tau3_hat          (50)

with ``u = U cos(beta_hat)``, ``v = U sin(beta_hat)`` and the nominal model.
Substituting into the yaw dynamics (5) gives
``s_psi' = -k4 sig^rho6(s_psi) - (k5 sgn(s_psi) - (tau_3 - tau3_hat)) / m33``.

Singularity. The paper's surface has ``phi(x) = x^(p1/q1)``: for odd
``p1 < q1`` that is the real odd root ``sig^alpha(x)``, and its derivative
``alpha |x|^((p1 - q1)/q1)`` in (50) is unbounded at ``psi_tilde = 0``
(the classic TSM singularity: ``tau_r`` would be infinite whenever
``psi_tilde = 0`` with ``r_tilde != 0``). This block uses the standard
*bounded* (switched, C1) surface: ``phi`` is the paper's ``sig^alpha`` for
``|x| >= eps``, and inside the band ``|x| < eps`` the smooth odd
substitute ``phi(x) = l1 x + l2 x |x|`` with
``l1 = (2 - alpha) eps^(alpha - 1)``, ``l2 = (alpha - 1) eps^(alpha - 2)``,
which matches ``sig^alpha`` in value and slope at ``|x| = eps``. Then

* (49) and (50) are exactly the paper's outside the band;
* ``phi'`` is bounded by ``l1`` (5.67 for ``eps = 1e-3``), so ``tau_r`` is
  finite at ``psi_tilde = 0``;
* the law always uses the derivative of the surface it actually defines,
  so ``s_psi' = -k4 sig^rho6(s_psi) + ...`` holds everywhere (no neglected
  term, unlike clipping only the power in (50)); on ``s_psi = 0`` the
  heading error converges in finite time down to the band and
  exponentially (rate ``a + b l1``, about 8 1/s) inside it.

The nonsingular TSM (``s = x + r_tilde^(q/p) / b``) was not chosen: it
changes the structure of (49) and would make the paper's ``a, b`` meaningless.

Defaults: the paper's Section 6 ``a = 5``, ``b = 0.5`` (its "beta1, beta2"),
``p1 = 7``, ``q1 = 9``, ``k4 = 2.5`` (per unit inertia, multiplies ``m33``).
Not in the paper:

* ``k5 = 0.2`` N m: the paper's surge switching gain ``k3 = 0.2`` reused for
  yaw (the same role: dominate the FGO's residual; the FGO removes most of
  the disturbance, so a small switching gain avoids chattering of a
  4.45e9 kg m^2 hull).
* ``rho6 = 0.9``: as the paper's FGO exponents; close to 1 keeps the local
  gain of ``sig^rho6`` near ``s_psi = 0`` moderate for fixed-step runs.
* ``eps_tsm = 1e-3`` rad (0.06 deg): well below any heading accuracy of
  interest, yet the bounded gain ``b l1`` stays small against ``a``.
* ``eps_heading = 0`` (exact): the smoothing width of ``sig^rho6(s_psi)``
  and ``sgn(s_psi)`` (``utils.sig_s``; rad/s); linearisation uses 1e-3.
  The surface term ``phi`` needs none: it is C1 with a bounded slope.

No limit of its own: the output is the *commanded* moment ``tau_r_c`` of the
loop, and the thrusters' limit lives in one place, the actuator block
(``amsv_blocks.actuator``, ``build_loop(..., actuator_limits=True)``), which
gives the vessel and the FGO the applied moment. (A clip here as well would
hide the saturation from the anti-windup: python-control hands every
block's parameters to every block, so a shared ``tau_r_max`` key clipped
the command to the applied value.) ``SUPPLY_TAU_R_MAX`` is the actuator's
constant: the supply vessel's two bow tunnel thrusters (2.4 N/rpm^2,
250 rpm, arms 30 m and 22 m), ``2.4 * 250^2 * (30 + 22) = 7.8e6 N m``; with
``d33 = 3.85e8 kg m^2/s`` it sustains ``r = 0.02 rad/s``.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .actuator import SUPPLY_TAU_R_MAX
from .utils import check_in_interval, check_positive, sig_s, wrap_s
from .vessel import nominal_params

__all__ = [
    "DEFAULT_PARAMS",
    "SUPPLY_TAU_R_MAX",
    "SPEC",
    "heading_block",
    "heading_control",
    "heading_output",
    "tsm_phi",
    "validate_params",
]

_NOMINAL = nominal_params()

DEFAULT_PARAMS = {
    "a_tsm": 5.0,  # linear surface gain a ("beta1" in the paper) (1/s)
    "b_tsm": 0.5,  # fractional surface gain b ("beta2") (rad^(1-p1/q1)/s)
    "p1": 7,  # odd numerator of the TSM exponent, p1 < q1 (-)
    "q1": 9,  # odd denominator of the TSM exponent (-)
    "k4": 2.5,  # yaw fractional-power gain, per unit inertia (1/s * (rad/s)^(1-rho6))
    "k5": 0.2,  # yaw switching gain (N m)
    "rho6": 0.9,  # yaw exponent, 0 < rho6 < 1 (-)
    "eps_tsm": 1e-3,  # half-width of the band around psi_tilde = 0 (rad)
    "eps_heading": 0.0,  # smoothing width of sig^rho6 and sgn of s_psi (rad/s); 0 = exact (simulation)
    "m11_nom": _NOMINAL["m11_nom"],  # nominal surge inertia (kg)
    "m22_nom": _NOMINAL["m22_nom"],  # nominal sway inertia (kg)
    "m33_nom": _NOMINAL["m33_nom"],  # nominal yaw inertia (kg m^2)
    "d33_nom": _NOMINAL["d33_nom"],  # nominal yaw damping (kg m^2/s)
}


def _check_odd(name: str, value) -> int:
    v = check_positive(name, value)
    if v != int(v) or int(v) % 2 != 1:
        raise ValueError(f"parameter {name!r} must be an odd positive integer, got {value!r}")
    return int(v)


def validate_params(p: dict) -> dict:
    """Check the TSM gains in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats (``p1``, ``q1`` as ints).
    """
    for key in ("a_tsm", "b_tsm", "k4", "k5"):
        p[key] = check_positive(key, p[key])
    p["p1"] = _check_odd("p1", p["p1"])
    p["q1"] = _check_odd("q1", p["q1"])
    if not p["p1"] < p["q1"]:
        raise ValueError(f"parameters 'p1' < 'q1' required, got p1={p['p1']}, q1={p['q1']}")
    p["rho6"] = check_in_interval("rho6", p["rho6"], 0.0, 1.0)
    p["eps_tsm"] = check_in_interval("eps_tsm", p["eps_tsm"], 0.0, 1.0)
    p["eps_heading"] = check_positive("eps_heading", p["eps_heading"], allow_zero=True)
    for key in ("m11_nom", "m22_nom", "m33_nom"):
        p[key] = check_positive(key, p[key])
    p["d33_nom"] = check_positive("d33_nom", p["d33_nom"], allow_zero=True)
    return p


@compilable
def tsm_phi(x, alpha, eps):
    """The bounded TSM surface term and its slope, ``(phi(x), phi'(x))``.

    ``phi = sig^alpha(x)`` for ``|x| >= eps``; ``l1 x + l2 x |x|`` inside,
    C1 at ``|x| = eps`` (see the module docstring).

    Parameters
    ----------
    x : float
        Heading error ``psi_tilde`` (rad).
    alpha : float
        ``p1 / q1``.
    eps : float
        Band half-width (rad).

    Returns
    -------
    tuple of float
        ``(phi, phi')``.
    """
    ax = abs(x)
    if ax >= eps:
        return sig_s(x, alpha, 0.0), alpha * ax ** (alpha - 1.0)
    l1 = (2.0 - alpha) * eps ** (alpha - 1.0)
    l2 = (alpha - 1.0) * eps ** (alpha - 2.0)
    return l1 * x + l2 * x * ax, l1 + 2.0 * l2 * ax


@compilable
def heading_control(
    psi, r, speed, beta_hat, psi_d, psi_d_dot, psi_d_ddot, tau3_hat,
    a_tsm, b_tsm, p1, q1, k4, k5, rho6, eps_tsm, eps_heading, m11_nom, m22_nom, m33_nom, d33_nom,
):
    """The yaw moment (50) (the command, unclipped) and the surface (49).

    Parameters
    ----------
    psi, r, speed, beta_hat : float
        Heading (rad), yaw rate (rad/s), ``U`` (m/s), ``beta_hat`` (rad).
    psi_d, psi_d_dot, psi_d_ddot : float
        Heading command and its derivatives.
    tau3_hat : float
        FGO yaw disturbance estimate (N m).
    a_tsm, b_tsm, p1, q1, k4, k5, rho6, eps_tsm, eps_heading, m11_nom, m22_nom, m33_nom, d33_nom : float
        See ``DEFAULT_PARAMS`` (``heading_control(..., **params)``).

    Returns
    -------
    tuple of float
        ``(tau_r, s_psi)`` in N m and rad/s.
    """
    alpha = p1 / q1
    psi_t = wrap_s(psi - psi_d)
    r_t = r - psi_d_dot
    phi, dphi = tsm_phi(psi_t, alpha, eps_tsm)
    s_psi = r_t + a_tsm * psi_t + b_tsm * phi
    su = speed * math.cos(beta_hat)
    sv = speed * math.sin(beta_hat)
    tau = (
        -(m11_nom - m22_nom) * su * sv
        + d33_nom * r
        + m33_nom * psi_d_ddot
        - m33_nom * (a_tsm + b_tsm * dphi) * r_t
        - m33_nom * k4 * sig_s(s_psi, rho6, eps_heading)
        - k5 * sig_s(s_psi, 0.0, eps_heading)  # sgn, sgn(0) = 0
        - tau3_hat
    )
    return tau, s_psi


@compilable
def heading_output(
    t, x, u, a_tsm, b_tsm, p1, q1, k4, k5, rho6, eps_tsm, eps_heading, m11_nom, m22_nom, m33_nom, d33_nom
):
    """Outputs ``(tau_r, s_psi)`` of (49)-(50).

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[psi, r, U, beta_hat, psi_d, psi_d_dot, psi_d_ddot, tau3_hat]``.
    a_tsm, b_tsm, p1, q1, k4, k5, rho6, eps_tsm, eps_heading, m11_nom, m22_nom, m33_nom, d33_nom : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    return heading_control(
        u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7],
        a_tsm, b_tsm, p1, q1, k4, k5, rho6, eps_tsm, eps_heading, m11_nom, m22_nom, m33_nom, d33_nom,
    )


SPEC = BlockSpec(
    name="heading",
    states=(),
    inputs=("psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot", "psi_d_ddot", "tau3_hat"),
    outputs=("tau_r", "s_psi"),
    defaults=DEFAULT_PARAMS,
    output=heading_output,
    feedthrough={
        "tau_r": ("psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot", "psi_d_ddot", "tau3_hat"),
        "s_psi": ("psi", "r", "psi_d", "psi_d_dot"),
    },
    validate=validate_params,
    smoothing={"eps_heading": 1e-3},  # rad/s: s_psi of the steady runs stays below it
)


def heading_block(params: dict | None = None, name: str = "heading") -> Block:
    """TSM heading controller (49)-(50) as a static ``control.NonlinearIOSystem``.

    Inputs
    ------
    psi : heading (rad)
    r : yaw rate (rad/s)
    U : speed over ground (m/s)
    beta_hat : sideslip estimate (rad)
    psi_d, psi_d_dot, psi_d_ddot : heading command and its derivatives
        (rad, rad/s, rad/s^2), from the command filter
    tau3_hat : yaw disturbance estimate of the FGO (N m)

    Outputs
    -------
    tau_r : yaw moment command (N m), the loop's ``tau_r_c`` (to the actuator)
    s_psi : sliding variable (49) (rad/s)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: ``a_tsm``, ``b_tsm``, ``p1``,
        ``q1``, ``k4``, ``k5``, ``rho6``, ``eps_tsm``, ``eps_heading`` and the
        nominal model.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive gain, ``p1``/``q1`` not odd positive integers with
        ``p1 < q1``, ``rho6`` outside (0, 1), ``eps_tsm`` outside (0, 1), or an
        unknown key; the message names it.
    """
    return make_block(SPEC, params, name)
