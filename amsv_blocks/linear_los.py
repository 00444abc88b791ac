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
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_positive, wrap_s

__all__ = ["DEFAULT_PARAMS", "SPEC", "linear_los_block", "linear_los_output", "validate_params"]

DEFAULT_PARAMS = {
    "Delta_lin": 381.0,  # linear LOS look-ahead distance (m)
}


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
        ``Delta_lin`` not a positive finite number.
    """
    p["Delta_lin"] = check_positive("Delta_lin", p["Delta_lin"])
    return p


@compilable
def linear_los_output(t, x, u, Delta_lin):
    """Output ``(psi_los,)``: ``gamma_p - atan(y_e / Delta_lin) - beta_hat``, wrapped.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[y_e, gamma_p, beta_hat]`` (m, rad, rad).
    Delta_lin : float
        Look-ahead (m).

    Returns
    -------
    tuple of float
        ``(psi_los,)`` in ``(-pi, pi]``.
    """
    return (wrap_s(u[1] - math.atan(u[0] / Delta_lin) - u[2]),)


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
        Overrides of ``DEFAULT_PARAMS`` (``Delta_lin``).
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
