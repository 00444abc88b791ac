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

Defaults are the paper's Section 6: ``Delta = 5 L = 381 m``, ``rho2 = 0.45``.
"""

from __future__ import annotations

import math

import control as ct

from .utils import check_in_interval, check_positive, merge_params, sig, wrap_angle

__all__ = ["DEFAULT_PARAMS", "los_block", "los_heading", "validate_params"]

DEFAULT_PARAMS = {
    "Delta": 381.0,  # look-ahead distance, 5 ship lengths (m)
    "rho2": 0.45,  # LOS / path-update exponent, 0 < rho2 < 0.5 (-)
}

_INPUTS = ["y_e", "gamma_p", "beta_hat"]
_OUTPUTS = ["psi_los"]


def validate_params(p: dict) -> dict:
    """Check the LOS gains in place; raise ``ValueError`` naming a bad one."""
    p["Delta"] = check_positive("Delta", p["Delta"])
    p["rho2"] = check_in_interval("rho2", p["rho2"], 0.0, 0.5)
    return p


def los_heading(y_e, gamma_p, beta_hat, delta, rho2):
    """The LOS heading command (34), wrapped to ``(-pi, pi]`` (rad)."""
    return wrap_angle(gamma_p - math.atan(sig(y_e, rho2) / delta) - beta_hat)


def _los_output(t, x, u, params):
    return [los_heading(u[0], u[1], u[2], params["Delta"], params["rho2"])]


def los_block(params: dict | None = None, name: str = "los") -> ct.NonlinearIOSystem:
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
        Overrides of ``DEFAULT_PARAMS`` (``Delta``, ``rho2``).
    name : str
        System name.

    Raises
    ------
    ValueError
        ``Delta`` not positive, ``rho2`` outside (0, 0.5), or an unknown key.
    """
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "los"))
    return ct.nlsys(
        None,
        _los_output,
        inputs=list(_INPUTS),
        outputs=list(_OUTPUTS),
        name=name,
        params=p,
    )
