"""Finite-time line-of-sight (LOS) guidance law, (34).

    psi_los = gamma_p - atan(sig^rho2(y_e) / Delta) - beta_hat        (34)

``beta_hat`` is the ESO's sideslip estimate (14); ``Delta`` the look-ahead
distance; ``0 < rho2 < 0.5``. ``rho2`` is the same exponent as in the path
point update law (35) (the reference block uses it there), so the key is
shared on purpose.

Sign convention: ``y_e > 0`` means the ship is to the left of the path
(``y_e = -(x - x_p) sin(gamma_p) + (y - y_p) cos(gamma_p)``), so the
command turns it right, towards the path. For small angles and
``beta_hat = beta`` the closed guidance loop is
``y_e' ~ -U sig^rho2(y_e) / Delta``, finite-time.

The output is wrapped to ``(-pi, pi]``. The law is memoryless; its rate
``psi_d'`` is unbounded near ``y_e = 0`` (``|y_e|^(rho2 - 1)``), so the
heading controller takes ``psi_d'``, ``psi_d''`` from the command filter
(``amsv_blocks.command_filter``), not from differentiating (34).

Defaults are the values the documentation runs: ``rho2 = 0.45`` (the
paper's) and ``Delta = 15`` (unit m^rho2): with the paper's ``5 L = 381 m``
(34) brings a 30 m offset into the 5 % band only after about
``3.17 Delta / U`` s (1200 s at 3 m/s), 15 is the value the same estimate
gives for the paper's 45 s (``systems/scenario.py``). The paper's literal
381 m is ``amsv_blocks.parameter_sets.PAPER_SECTION6``.
``eps_los`` (default 0, exact) smooths ``sig^rho2`` over a width in metres
(``utils.sig_s``); linearisation uses 0.05 m (``SPEC.smoothing``).
"""

from __future__ import annotations

import math

from . import eso
from ._factory import Block, BlockSpec, compilable, make_block
from .guidance import DAMPING, LOOKAHEAD, GuidanceBlock, GuidanceLaw
from .utils import check_in_interval, check_positive, sig_s, wrap_s

__all__ = ["DEFAULT_PARAMS", "SPEC", "FT_ESO_LOS", "ft_eso_los_gains", "los_block", "los_heading", "los_output",
           "validate_params"]

DEFAULT_PARAMS = {
    "Delta": 15.0,  # look-ahead (m^rho2); the paper's 5 L = 381 m is parameter_sets.PAPER_SECTION6
    "rho2": 0.45,  # LOS / path-update exponent, 0 < rho2 < 0.5 (-)
    "eps_los": 0.0,  # smoothing width of sig^rho2(y_e) (m); 0 = exact (simulation)
}


def validate_params(p: dict) -> dict:
    """Check the LOS gains in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["Delta"] = check_positive("Delta", p["Delta"])
    p["rho2"] = check_in_interval("rho2", p["rho2"], 0.0, 0.5)
    p["eps_los"] = check_positive("eps_los", p["eps_los"], allow_zero=True)
    return p


@compilable
def los_heading(y_e, gamma_p, beta_hat, Delta, rho2, eps_los=0.0):
    """The LOS heading command (34), wrapped to ``(-pi, pi]`` (rad).

    Parameters
    ----------
    y_e : float
        Cross-track error (m).
    gamma_p, beta_hat : float
        Path tangent angle and sideslip estimate (rad).
    Delta, rho2 : float
        Look-ahead (m) and exponent of (34).
    eps_los : float
        Smoothing width of ``sig^rho2`` (m), 0 = exact.

    Returns
    -------
    float
        ``psi_los`` (rad).
    """
    return wrap_s(gamma_p - math.atan(sig_s(y_e, rho2, eps_los) / Delta) - beta_hat)


@compilable
def los_output(t, x, u, Delta, rho2, eps_los):
    """Output ``(psi_los,)`` of (34) from ``u = [y_e, gamma_p, beta_hat]``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[y_e, gamma_p, beta_hat]``.
    Delta, rho2, eps_los : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    return (los_heading(u[0], u[1], u[2], Delta, rho2, eps_los),)


SPEC = BlockSpec(
    name="los",
    states=(),
    inputs=("y_e", "gamma_p", "beta_hat"),
    outputs=("psi_los",),
    defaults=DEFAULT_PARAMS,
    output=los_output,
    feedthrough={"psi_los": ("y_e", "gamma_p", "beta_hat")},
    validate=validate_params,
    smoothing={"eps_los": 0.05},  # m: y_e is smooth beyond a few cm
)


def los_block(params: dict | None = None, name: str = "los") -> Block:
    """Finite-time LOS guidance (34) as a static ``control.NonlinearIOSystem``.

    Inputs
    ------
    y_e : cross-track error (m)
    gamma_p : path tangent angle (rad)
    beta_hat : sideslip estimate (rad)

    Outputs
    -------
    psi_los : LOS heading command (rad), wrapped to ``(-pi, pi]``

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``Delta``, ``rho2``, ``eps_los``).
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        ``Delta`` not positive, ``rho2`` outside (0, 0.5), a negative
        ``eps_los``, or an unknown key.
    """
    return make_block(SPEC, params, name)


def ft_eso_los_gains(z, speed: float, length: float) -> dict:
    """The FT-ESO-LOS loop's gains at a point of its dimensionless gain space.

    ``Delta = delta L`` (the equivalent linear look-ahead at a 1 m
    cross-track error: ``Delta_eq(y) = Delta |y|^(1 - rho2)`` is ``Delta``
    there) and the ESO's ``lambda2`` of the damping ratio ``zeta``
    (``amsv_blocks.eso.eso_lambda2``).

    Parameters
    ----------
    z : Mapping
        ``delta`` (-) and ``zeta`` (-).
    speed : float
        Cruise speed (m/s).
    length : float
        Ship length ``L`` (m).

    Returns
    -------
    dict
        ``Delta`` (m^(1 - rho2)), ``lambda2``.
    """
    return {"Delta": float(z["delta"]) * length, "lambda2": eso.eso_lambda2(float(z["zeta"]), speed)}


#: The paper's law: the finite-time ESO (14) feeding the finite-time LOS law (34).
FT_ESO_LOS = GuidanceLaw(
    name="ft-eso-los",
    blocks={"eso": GuidanceBlock(eso.eso_block, eso.DEFAULT_PARAMS),
            "los": GuidanceBlock(los_block, DEFAULT_PARAMS)},
    connections=eso.ESO_CONNECTIONS + (
        ("los.y_e", "reference.y_e"),
        ("los.gamma_p", "reference.gamma_p"),
        ("los.beta_hat", "eso.beta_hat"),
    ),
    psi_los="los.psi_los",
    beta_hat="eso.beta_hat",
    outputs=(("ye_hat", "eso.ye_hat"),),
    gains=(LOOKAHEAD, DAMPING),
    block_gains=ft_eso_los_gains,
    kind="paper",
    doc="finite-time ESO (14) + finite-time LOS (34): the paper's law",
)
