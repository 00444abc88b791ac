"""Each subsystem's error dynamics, linearised, and the laws' convergence times.

The gains are read from the blocks' ``DEFAULT_PARAMS`` with the caller's
overrides (``block_gains``): nothing here restates a gain.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Mapping

import numpy as np

from .stability import eso_A0

__all__ = ["GAIN_MODULES", "block_gains", "error_dynamics_eigenvalues", "tsm_reaching_time", "surge_convergence_time"]

#: Block modules whose ``DEFAULT_PARAMS`` the error dynamics read.
GAIN_MODULES = (
    "amsv_blocks.eso", "amsv_blocks.los", "amsv_blocks.reference", "amsv_blocks.fgo", "amsv_blocks.surge",
    "amsv_blocks.heading", "amsv_blocks.command_filter", "amsv_blocks.alos", "amsv_blocks.ilos",
)  # fmt: skip


def block_gains(overrides: Mapping | None = None) -> dict:
    """Every block default of ``GAIN_MODULES``, with ``overrides`` applied.

    Parameters
    ----------
    overrides : Mapping, optional
        Parameter values that replace the defaults (a scenario's overrides);
        keys of other blocks are ignored.

    Returns
    -------
    dict
        Key -> value.
    """
    p = {}
    for mod in GAIN_MODULES:
        p.update(importlib.import_module(mod).DEFAULT_PARAMS)
    if overrides:
        p.update({k: v for k, v in overrides.items() if k in p and v is not None})
    return p


def tsm_reaching_time(psi_tilde0: float, a: float, b: float, p1: float, q1: float) -> float:
    """Time to reach ``psi_tilde = 0`` on ``s_psi = 0`` (the bound after (49), s).

    ``psi_tilde' = -a psi_tilde - b psi_tilde^(p1/q1)`` reaches 0 at
    ``q1 / (a (q1 - p1)) ln((a |psi_tilde0|^((q1 - p1)/q1) + b) / b)``.

    Parameters
    ----------
    psi_tilde0 : float
        Initial heading error (rad).
    a, b : float
        The TSM gains (the paper's beta1, beta2; ``a_tsm``, ``b_tsm``).
    p1, q1 : float
        The TSM exponent ``p1 / q1``.

    Returns
    -------
    float
        The time (s).
    """
    x = abs(float(psi_tilde0)) ** ((q1 - p1) / q1)
    return q1 / (a * (q1 - p1)) * math.log((a * x + b) / b)


def surge_convergence_time(u_tilde0: float, k2: float, rho5: float) -> float:
    """Finite time of ``u_tilde' = -k2 sig^rho5(u_tilde)`` (Theorem 4, (51)), s.

    ``L_su = u_tilde^2 / 2`` obeys ``L_su' = -k2 2^((1+rho5)/2) L_su^((1+rho5)/2)``,
    which reaches 0 at ``|u_tilde0|^(1-rho5) / (k2 (1 - rho5))``.

    Parameters
    ----------
    u_tilde0 : float
        Initial surge error (m/s).
    k2, rho5 : float
        Gain and exponent of (48).

    Returns
    -------
    float
        The time (s).
    """
    return abs(float(u_tilde0)) ** (1.0 - rho5) / (k2 * (1.0 - rho5))


def error_dynamics_eigenvalues(gains: Mapping, speed: float = 3.0, slope: Mapping | None = None) -> dict:
    """Eigenvalues of each subsystem's linearised error dynamics.

    ``sig^rho(x)`` has no slope at 0; each term is replaced by ``g x`` with
    the local slope ``g`` given per exponent key (``slope`` maps ``"rho1"``
    ... ``"rho6"`` to ``g``; default 1, i.e. exponents set to 1). The
    error dynamics (derivations in the blocks' docstrings):

    * ESO (15): ``A0`` of (17) with ``mu1 = g1``, ``mu2 = U``;
    * FT-LOS + path law (34)-(35): ``y_e' = -U g2 y_e / Delta``,
      ``x_e' = -k1 g2 x_e``;
    * FGO (47): ``s^2 + lambda3 g3 s + lambda4 g3`` (surge), the same with
      ``lambda5, lambda6, g4`` (yaw);
    * surge (48): ``u_tilde' = -k2 g5 u_tilde``;
    * heading (49)-(50): ``s_psi' = -k4 g6 s_psi`` and, on ``s_psi = 0``,
      ``psi_tilde' = -(a + b l1) psi_tilde`` (``l1`` the slope of the
      bounded TSM term at 0);
    * command filter: ``s^2 + 2 zeta_f omega_f s + omega_f^2``;
    * ALOS: ``s^2 + (U/Delta) s + gamma U^2``; ILOS:
      ``s^2 + (U/Delta) s + U sigma / Delta^2``.

    Parameters
    ----------
    gains : Mapping
        Every gain named above (``block_gains``).
    speed : float
        ``U`` (m/s).
    slope : Mapping, optional
        ``"rho1"`` ... ``"rho6"`` -> local slope ``g``.

    Returns
    -------
    dict
        Subsystem -> list of complex eigenvalues (1/s).
    """
    p = gains
    g = {f"rho{i}": 1.0 for i in range(1, 7)}
    if slope:
        g.update(slope)
    U = float(speed)
    alpha = p["p1"] / p["q1"]
    l1 = (2.0 - alpha) * p["eps_tsm"] ** (alpha - 1.0)

    def roots(*c):
        return [complex(z) for z in np.roots(c)]

    return {
        "eso": [complex(z) for z in np.linalg.eigvals(eso_A0(p["lambda1"], p["lambda2"], p["rho1"], g["rho1"], U))],
        "los_cross_track": [complex(-U * g["rho2"] / p["Delta"])],
        "path_point_along_track": [complex(-p["k1"] * g["rho2"])],
        "fgo_surge": roots(1.0, p["lambda3"] * g["rho3"], p["lambda4"] * g["rho3"]),
        "fgo_yaw": roots(1.0, p["lambda5"] * g["rho4"], p["lambda6"] * g["rho4"]),
        "surge": [complex(-p["k2"] * g["rho5"])],
        "heading_surface": [complex(-p["k4"] * g["rho6"])],
        "heading_on_surface": [complex(-(p["a_tsm"] + p["b_tsm"] * l1))],
        "command_filter": roots(1.0, 2.0 * p["zeta_f"] * p["omega_f"], p["omega_f"] ** 2),
        "alos": roots(1.0, U / p["Delta_alos"], p["gamma_alos"] * U * U),
        "ilos": roots(1.0, U / p["Delta_ilos"], U * p["sigma_ilos"] / p["Delta_ilos"] ** 2),
    }
