"""Finite-time extended state observer (ESO) for the sideslip angle, (14).

The cross-track kinematics (4), with the small-sideslip form (12),

    y_e' = U sin(N) + U cos(N) beta - gamma_p' x_e,     N = psi - gamma_p,

are observed with ``x1 = y_e`` and the extended state ``x2 = beta``
(``h(t) = beta'`` unknown). Every *known* term, including the curvature
coupling ``-gamma_p' x_e`` of (4), is put into ``z1'``; only ``beta`` is
extended, which keeps the extended state small and the observer bandwidth
free for it (the paper's point against [11])::

    z1' = U sin(N) + U cos(N) z2 - gamma_p' x_e + lambda1 sig^rho1(y_e - z1)
    z2' =                                         lambda2 sig^rho1(y_e - z1)
    beta_hat = z2,  ye_hat = z1

Error dynamics (15), ``e1 = y_e - z1``, ``e2 = beta - z2`` (exact when the
plant obeys the small-sideslip model)::

    e1' = U cos(N) e2 - lambda1 sig^rho1(e1)
    e2' = -lambda2 sig^rho1(e1) + beta'

Both correction terms use the exponent ``rho1`` as the paper writes (14)
(EQUATIONS.md). With ``rho1 -> 1`` and ``U cos(N) = U`` the linearised error
polynomial is ``s^2 + lambda1 s + U lambda2``.

Defaults are the paper's Section 6: ``lambda1 = 20``, ``lambda2 = 400``,
``rho1 = 0.9`` (``0.5 < rho1 < 1`` required by Theorem 1).
"""

from __future__ import annotations

import math

from ._factory import BlockSpec, Block, compilable, make_block
from .utils import check_in_interval, check_positive, sig_s, wrap_s

__all__ = ["DEFAULT_PARAMS", "SPEC", "NOISE_BETA_TOL", "ESO_CONNECTIONS", "eso_block", "eso_lambda2", "eso_update",
           "eso_output", "validate_params", "noise_limited_gains"]

DEFAULT_PARAMS = {
    "lambda1": 20.0,  # ESO gain on sig^rho1(y_e - z1) in z1' (1/s * m^(1-rho1))
    "lambda2": 400.0,  # ESO gain on sig^rho1(y_e - z1) in z2' (rad/s per m^rho1)
    "rho1": 0.9,  # ESO exponent, 0.5 < rho1 < 1 (-)
    "eps_eso": 0.0,  # smoothing width of sig^rho1 (m); 0 = exact (simulation)
}

#: The sideslip error a measured position's error may cause through the observer (rad): 3 deg.
NOISE_BETA_TOL = math.radians(3.0)

def validate_params(p: dict) -> dict:
    """Check the ESO gains in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["lambda1"] = check_positive("lambda1", p["lambda1"])
    p["lambda2"] = check_positive("lambda2", p["lambda2"])
    p["rho1"] = check_in_interval("rho1", p["rho1"], 0.5, 1.0)
    p["eps_eso"] = check_positive("eps_eso", p["eps_eso"], allow_zero=True)
    return p


@compilable
def eso_update(t, x, u, lambda1, lambda2, rho1, eps_eso):
    """Right-hand side of (14).

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[z1, z2]`` (m, rad).
    u : array_like
        ``[y_e, x_e, U, psi, gamma_p, gamma_p_dot]``.
    lambda1, lambda2, rho1 : float
        The gains of (14).
    eps_eso : float
        Smoothing width of ``sig^rho1`` (m), 0 = exact.

    Returns
    -------
    tuple of float
        ``(z1', z2')``.
    """
    z1, z2 = x[0], x[1]
    y_e, x_e, speed = u[0], u[1], u[2]
    n_ang = wrap_s(u[3] - u[4])
    corr = sig_s(y_e - z1, rho1, eps_eso)
    dz1 = speed * math.sin(n_ang) + speed * math.cos(n_ang) * z2 - u[5] * x_e + lambda1 * corr
    dz2 = lambda2 * corr
    return (dz1, dz2)


@compilable
def eso_output(t, x, u):
    """Outputs ``(beta_hat, ye_hat) = (z2, z1)``: states only.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[z1, z2]``.
    u : array_like
        Inputs, unused.

    Returns
    -------
    tuple of float
    """
    return (x[1], x[0])


SPEC = BlockSpec(
    name="eso",
    states=("z1", "z2"),
    inputs=("y_e", "x_e", "U", "psi", "gamma_p", "gamma_p_dot"),
    outputs=("beta_hat", "ye_hat"),
    defaults=DEFAULT_PARAMS,
    update=eso_update,
    output=eso_output,
    feedthrough={},
    validate=validate_params,
    smoothing={"eps_eso": 0.05},  # m: y_e - z1 is smooth beyond a few cm
)


def noise_limited_gains(lambda1: float, lambda2: float, sigma_m: float,
                        beta_tol: float = NOISE_BETA_TOL) -> tuple[float, float]:
    """The observer's gains slowed so that a measured ``y_e``'s error moves ``beta_hat`` by at most ``beta_tol``.

    Linearised (``rho1 -> 1``), an error ``n`` on the measured ``y_e``
    reaches the sideslip estimate through::

        z2 / n = lambda2 s / (s^2 + lambda1 s + U lambda2),

    whose gain between the polynomial's roots is ``lambda2 / lambda1`` rad
    per metre (below them ``s / U``: the observer differentiates the
    position). A GNSS position through the position filter carries a
    metre-level error across that band, so ``sigma_m`` of it becomes
    ``(lambda2 / lambda1) sigma_m`` of sideslip error. Scaling
    ``lambda1 -> lambda1 / k``, ``lambda2 -> lambda2 / k^2`` divides the
    roots and that gain by ``k`` and keeps the polynomial's damping; ``k =
    max(1, (lambda2 / lambda1) sigma_m / beta_tol)``.

    Parameters
    ----------
    lambda1, lambda2 : float
        The gains of (14).
    sigma_m : float
        Standard deviation of the measured position's error per axis (m), ``>= 0``.
    beta_tol : float
        The sideslip error allowed (rad), ``> 0``.

    Returns
    -------
    tuple of float
        ``(lambda1, lambda2)``, unchanged when ``k = 1`` (an ideal or a
        centimetre-level position).

    Raises
    ------
    ValueError
        A gain or ``beta_tol`` not positive, ``sigma_m`` negative (named).
    """
    lambda1 = check_positive("lambda1", lambda1)
    lambda2 = check_positive("lambda2", lambda2)
    sigma_m = check_positive("sigma_m", sigma_m, allow_zero=True)
    beta_tol = check_positive("beta_tol", beta_tol)
    k = max(1.0, lambda2 / lambda1 * sigma_m / beta_tol)
    if k == 1.0:
        return lambda1, lambda2
    return lambda1 / k, lambda2 / (k * k)


def eso_block(params: dict | None = None, name: str = "eso") -> Block:
    """Finite-time sideslip ESO (14) as a ``control.NonlinearIOSystem``.

    States
    ------
    z1 : estimate of the cross-track error (m)
    z2 : estimate of the sideslip angle ``beta`` (rad)

    Inputs
    ------
    y_e, x_e : cross- and along-track errors (m)
    U : speed over ground (m/s)
    psi : heading (rad)
    gamma_p : path tangent angle (rad)
    gamma_p_dot : path tangent rate ``kappa_p s'`` (rad/s)

    Outputs
    -------
    beta_hat : sideslip estimate ``z2`` (rad)
    ye_hat : cross-track estimate ``z1`` (m)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``lambda1``, ``lambda2``, ``rho1``,
        ``eps_eso``).
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        ``lambda1`` or ``lambda2`` not positive, ``rho1`` outside (0.5, 1),
        or an unknown key; the message names the parameter.
    """
    return make_block(SPEC, params, name)


#: The ESO's own inputs in a loop, ``(destination, source)``: shared by the laws that use it
#: (``amsv_blocks.los.FT_ESO_LOS``, ``amsv_blocks.linear_los.ESO_LOS``).
ESO_CONNECTIONS = (
    ("eso.y_e", "reference.y_e"),
    ("eso.x_e", "reference.x_e"),
    ("eso.U", "vessel.U"),
    ("eso.psi", "vessel.psi"),
    ("eso.gamma_p", "reference.gamma_p"),
    ("eso.gamma_p_dot", "reference.gamma_p_dot"),
)


def eso_lambda2(zeta: float, speed: float) -> float:
    """The ESO gain ``lambda2`` of a damping ratio: ``lambda1^2 / (4 zeta^2 U)``, ``lambda1`` the default.

    Linearised about the path the ESO (14) has the polynomial
    ``s^2 + lambda1 s + U lambda2``; its damping ratio is
    ``zeta = lambda1 / (2 sqrt(U lambda2))`` (the fair protocol's
    dimensionless ``zeta``).

    Parameters
    ----------
    zeta : float
        Damping ratio (-).
    speed : float
        Cruise speed ``U`` (m/s).

    Returns
    -------
    float
        ``lambda2`` (rad/s per m^rho1).
    """
    return float(DEFAULT_PARAMS["lambda1"]) ** 2 / (4.0 * zeta**2 * speed)
