"""Plain (linear) line-of-sight guidance with a sideslip correction: the ablation laws.

Not a law of the paper: the fair comparison's ablation. The paper's
FT-ESO-LOS has two parts, the finite-time sideslip ESO (14) and the
finite-time LOS law (34). This block is the classical proportional LOS law
(lookahead-based steering, Fossen 2011, *Handbook*, Ch. 10; the law (34) with
``rho2 = 1`` and no ``sig`` term) with a sideslip correction::

    psi_los = gamma_p - atan(y_e / Delta_lin) - beta_hat

Sign conventions are those of (34): ``y_e > 0`` to the left of the path.
Its source of ``beta_hat`` makes the law:

* ``eso-los``: ``beta_hat`` from the ESO (14): the paper's observer feeding
  a plain LOS law, which isolates what the finite-time law (34) adds;
* ``los-true-beta``: ``beta_hat`` is the ship's **true** sideslip
  ``vessel.beta`` (``atan2(v, u)``, over ground). An **oracle, not
  realisable**: no sensor measures the sideslip without the sway velocity
  over ground; it bounds what any sideslip estimate can give this law.

Linearised about ``y_e = 0`` with a constant sideslip correctly compensated,
``y_e' = U sin(N + beta) ~ -(U / Delta_lin) y_e``: a first-order
cross-track mode with time constant ``Delta_lin / U``.

Default ``Delta_lin = 381 m``: the look-ahead of the other laws' defaults
(5 L, the paper's), so that the comparison changes only the law.

Capture option (every linear law: this block, ALOS, ILOS). A look-ahead
that depends on the cross-track error, Fossen's time-varying look-ahead
(Fossen 2023, *Handbook*, 2nd ed., Sec. 12.4; ``Delta_max = Delta``,
``Delta_min = Delta_far``)::

    Delta(y_e) = (Delta - Delta_far) exp(-k y_e^2) + Delta_far

(``capture_lookahead``): ``Delta`` on the path, ``Delta_far`` far from
it, the change over a width ``1/sqrt(k)``. Fossen's choice has
``Delta_far < Delta`` (a steep approach far away); under thruster limits
the capture wants the opposite, a gentle approach far away and a stiff
look-ahead near the path (the shape the finite-time law (34) has built
in), and either order is allowed. ``k = 0`` (the default) is the constant
look-ahead, bit for bit: the option is off.
"""

from __future__ import annotations

import math

from . import eso
from ._factory import Block, BlockSpec, compilable, make_block
from .guidance import DAMPING, LOOKAHEAD, Capture, GuidanceBlock, GuidanceLaw
from .utils import check_positive, wrap_s

__all__ = ["DEFAULT_PARAMS", "SPEC", "ESO_LOS", "LOS_TRUE_BETA", "capture_lookahead", "check_capture", "eso_los_gains",
           "linear_los_block", "linear_los_output", "los_true_beta_gains", "validate_params"]

DEFAULT_PARAMS = {
    "Delta_lin": 381.0,  # linear LOS look-ahead distance on the path (m)
    "Delta_far_lin": 381.0,  # capture option: look-ahead far from the path (m)
    "k_lin": 0.0,  # capture option: inverse square width of the change (1/m^2); 0 = off
}


@compilable
def capture_lookahead(y_e, Delta, Delta_far, k):
    """The cross-track-dependent look-ahead ``(Delta - Delta_far) exp(-k y_e^2) + Delta_far`` (m).

    Parameters
    ----------
    y_e : float
        Cross-track error (m).
    Delta : float
        Look-ahead on the path (m), Fossen's ``Delta_max``.
    Delta_far : float
        Look-ahead far from the path (m), Fossen's ``Delta_min``.
    k : float
        Inverse square width (1/m^2); 0 returns ``Delta`` itself.

    Returns
    -------
    float
    """
    if k == 0.0:
        return Delta
    w = math.exp(-k * y_e * y_e)
    return w * Delta + (1.0 - w) * Delta_far  # this form is Delta exactly on the path (w = 1)


def check_capture(p: dict, far: str, k: str) -> None:
    """Check a capture option's keys in place (``far > 0``, ``k >= 0``); the message names a bad one.

    Parameters
    ----------
    p : dict
        The block's parameters.
    far, k : str
        The keys of ``Delta_far`` and ``k``.
    """
    p[far] = check_positive(far, p[far])
    p[k] = check_positive(k, p[k], allow_zero=True)


def validate_params(p: dict) -> dict:
    """Check the linear LOS look-ahead in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.

    Raises
    ------
    ValueError
        ``Delta_lin`` or ``Delta_far_lin`` not a positive finite number, ``k_lin`` negative.
    """
    p["Delta_lin"] = check_positive("Delta_lin", p["Delta_lin"])
    check_capture(p, "Delta_far_lin", "k_lin")
    return p


@compilable
def linear_los_output(t, x, u, Delta_lin, Delta_far_lin, k_lin):
    """Output ``(psi_los,)``: ``gamma_p - atan(y_e / Delta(y_e)) - beta_hat``, wrapped.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[y_e, gamma_p, beta_hat]`` (m, rad, rad).
    Delta_lin, Delta_far_lin, k_lin : float
        Look-ahead on the path (m), far from it (m) and the width
        parameter (1/m^2) of ``capture_lookahead`` (``k_lin = 0``: the
        constant ``Delta_lin``).

    Returns
    -------
    tuple of float
        ``(psi_los,)`` in ``(-pi, pi]``.
    """
    delta = capture_lookahead(u[0], Delta_lin, Delta_far_lin, k_lin)
    return (wrap_s(u[1] - math.atan(u[0] / delta) - u[2]),)


SPEC = BlockSpec(
    name="linear_los",
    states=(),
    inputs=("y_e", "gamma_p", "beta_hat"),
    outputs=("psi_los",),
    defaults=DEFAULT_PARAMS,
    output=linear_los_output,
    feedthrough={"psi_los": ("y_e", "gamma_p", "beta_hat")},
    validate=validate_params,
)


def linear_los_block(params: dict | None = None, name: str = "linear_los") -> Block:
    """Linear LOS guidance with a sideslip correction as a static ``control.NonlinearIOSystem``.

    Inputs
    ------
    y_e : cross-track error (m)
    gamma_p : path tangent angle (rad)
    beta_hat : sideslip to compensate (rad): the ESO's estimate
        (``eso-los``) or the ship's true sideslip (``los-true-beta``, an
        oracle)

    Outputs
    -------
    psi_los : heading command (rad), wrapped to ``(-pi, pi]``

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``Delta_lin``; the capture
        option ``Delta_far_lin``, ``k_lin``).
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive look-ahead or an unknown key; the message names it.
    """
    return make_block(SPEC, params, name)


def eso_los_gains(z, speed: float, length: float) -> dict:
    """The ESO-LOS loop's gains at a point of its dimensionless gain space.

    ``Delta_lin = delta L`` and the ESO's ``lambda2`` of the damping ratio
    ``zeta`` (``amsv_blocks.eso.eso_lambda2``).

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
        ``Delta_lin`` (m), ``lambda2``.
    """
    return {"Delta_lin": float(z["delta"]) * length, "lambda2": eso.eso_lambda2(float(z["zeta"]), speed)}


def los_true_beta_gains(z, speed: float, length: float) -> dict:
    """The oracle's look-ahead at a point of its gain space: ``Delta_lin = delta L``.

    Parameters
    ----------
    z : Mapping
        ``delta`` (-).
    speed : float
        Cruise speed (m/s), unused.
    length : float
        Ship length ``L`` (m).

    Returns
    -------
    dict
        ``Delta_lin`` (m).
    """
    return {"Delta_lin": float(z["delta"]) * length}


_LINEAR_LOS = GuidanceBlock(linear_los_block, DEFAULT_PARAMS)
_CAPTURE = Capture("Delta_lin", "Delta_far_lin", "k_lin")

#: The ablation: the paper's ESO (14) feeding this plain linear LOS law.
ESO_LOS = GuidanceLaw(
    name="eso-los",
    blocks={"eso": GuidanceBlock(eso.eso_block, eso.DEFAULT_PARAMS), "linear_los": _LINEAR_LOS},
    connections=eso.ESO_CONNECTIONS + (
        ("linear_los.y_e", "reference.y_e"),
        ("linear_los.gamma_p", "reference.gamma_p"),
        ("linear_los.beta_hat", "eso.beta_hat"),
    ),
    psi_los="linear_los.psi_los",
    beta_hat="eso.beta_hat",
    outputs=(("ye_hat", "eso.ye_hat"),),
    gains=(LOOKAHEAD, DAMPING),
    block_gains=eso_los_gains,
    capture=_CAPTURE,
    kind="ablation",
    doc="the ESO (14) feeding a plain linear LOS law: what the finite-time law (34) adds",
)

#: The oracle: the linear LOS fed the ship's true sideslip, which is then the loop's ``beta_hat``
#: everywhere. Not realisable: the bound of what a sideslip estimate gives this law.
LOS_TRUE_BETA = GuidanceLaw(
    name="los-true-beta",
    blocks={"linear_los": _LINEAR_LOS},
    connections=(
        ("linear_los.y_e", "reference.y_e"),
        ("linear_los.gamma_p", "reference.gamma_p"),
        ("linear_los.beta_hat", "vessel.beta"),
    ),
    psi_los="linear_los.psi_los",
    beta_hat="vessel.beta",
    gains=(LOOKAHEAD,),
    block_gains=los_true_beta_gains,
    capture=_CAPTURE,
    kind="oracle",
    doc="linear LOS fed the true sideslip: an oracle, not realisable",
)
