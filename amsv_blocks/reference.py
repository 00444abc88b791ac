"""The reference generator: the planned path as a block.

The block's only state is the path parameter ``s`` (arc length, m) of the
path point ``(x_p, y_p)``, driven by the update law (35)::

    s' = U cos(psi - gamma_p + beta_hat) + k1 sig^rho2(x_e)

and it outputs the path-following errors (3)::

    x_e =  (x - x_p) cos(gamma_p) + (y - y_p) sin(gamma_p)
    y_e = -(x - x_p) sin(gamma_p) + (y - y_p) cos(gamma_p)

End-of-path behaviour
---------------------
``s`` is held in ``[0, path.length]``: when ``s`` is at an end and (35) would
push it further out, ``s' = 0`` (and so ``gamma_p' = 0``). The path point
then parks at the end pose; ``x_e`` grows as the vessel sails past, and
``y_e`` is the distance from the end's tangent line, so a guidance law keeps
steering along the straight extension of the last tangent. A state that an
integrator stepped slightly past an end is read as that end. Stopping the
mission (or replanning) at the end is the caller's decision.
"""

from __future__ import annotations

import math

import control as ct

from amsv_blocks.planning.path import ReferencePath
from amsv_blocks.utils import check_in_interval, check_positive, merge_params, sig

__all__ = ["DEFAULT_PARAMS", "reference_block", "initial_s", "reference_signals"]

DEFAULT_PARAMS = {
    "k1": 0.5,  # along-track gain of (35) (m^(1 - rho2)/s); paper Section 6
    "rho2": 0.45,  # fractional power of (34) and (35), 0 < rho2 < 1 (-); paper Section 6
}

INPUTS = ["x", "y", "psi", "U", "beta_hat"]
OUTPUTS = ["s", "x_p", "y_p", "gamma_p", "kappa_p", "gamma_p_dot", "s_dot", "x_e", "y_e"]
STATES = ["s"]


def _validate(p: dict) -> dict:
    p["k1"] = check_positive("k1", p["k1"], allow_zero=True)
    p["rho2"] = check_in_interval("rho2", p["rho2"], 0.0, 1.0)
    return p


def reference_signals(path: ReferencePath, s, x, y, psi, U, beta_hat, k1, rho2):
    """Everything the block computes at one instant (plain floats).

    Returns
    -------
    tuple
        ``(s, x_p, y_p, gamma_p, kappa_p, gamma_p_dot, s_dot, x_e, y_e)``
        with ``s`` clamped to ``[0, path.length]``.
    """
    L = path.length
    s = float(s)  # plain floats: numpy scalars make every operation below slower
    sc = 0.0 if s <= 0.0 else (L if s >= L else s)
    xp, yp, gp, kp = path.evaluate(sc)
    dx = float(x) - xp
    dy = float(y) - yp
    U = float(U)
    c = math.cos(gp)
    sn = math.sin(gp)
    x_e = dx * c + dy * sn  # (3)
    y_e = -dx * sn + dy * c  # (3)
    s_dot = U * math.cos(float(psi) - gp + float(beta_hat)) + k1 * sig(x_e, rho2)  # (35)
    # Never past the ends (see the module docstring).
    if (sc <= 0.0 and s_dot < 0.0) or (sc >= L and s_dot > 0.0):
        s_dot = 0.0
    return sc, xp, yp, gp, kp, kp * s_dot, s_dot, x_e, y_e


class _ReferenceFunctions:
    """Update and output functions bound to one path.

    A small class rather than closures so the block pickles (process pools,
    Dask workers).
    """

    __slots__ = ("path",)

    def __init__(self, path):
        self.path = path

    def updfcn(self, t, xs, u, params):
        """``[s']`` of (35)."""
        out = reference_signals(self.path, xs[0], u[0], u[1], u[2], u[3], u[4], params["k1"], params["rho2"])
        return [out[6]]

    def outfcn(self, t, xs, u, params):
        """The outputs, in the order of ``OUTPUTS``."""
        return list(reference_signals(self.path, xs[0], u[0], u[1], u[2], u[3], u[4], params["k1"], params["rho2"]))

    def __getstate__(self):
        return self.path

    def __setstate__(self, state):
        self.path = state


def reference_block(path: ReferencePath, params: dict | None = None, name: str = "reference") -> ct.NonlinearIOSystem:
    """The planned path as a ``control.NonlinearIOSystem`` (update law (35)).

    The path is captured by the block (it is immutable); everything that
    changes between runs is a parameter, an input or the initial state
    (use :func:`initial_s` for the latter).

    States
    ------
    s : path parameter, arc length of the path point (m), in ``[0, path.length]``

    Inputs
    ------
    x, y : vessel position (m)
    psi : vessel heading (rad)
    U : speed over ground (m/s)
    beta_hat : sideslip estimate (rad)

    Outputs
    -------
    s : path parameter, clamped to the path (m)
    x_p, y_p : path point (m)
    gamma_p : path tangent angle, unwrapped (rad)
    kappa_p : path curvature (1/m)
    gamma_p_dot : ``kappa_p s'`` (rad/s)
    s_dot : ``s'`` of (35), zero when it would leave the path (m/s)
    x_e, y_e : along-track and cross-track errors (3) (m)

    Parameters
    ----------
    path : ReferencePath
        The path to follow.
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``k1``, ``rho2``). ``rho2`` is the
        same quantity as in the LOS law (34), so one value serves both.
    name : str
        System name.

    Raises
    ------
    ValueError
        ``path`` is not a ``ReferencePath``, a parameter is out of range,
        or a key is unknown.
    """
    if not isinstance(path, ReferencePath):
        raise ValueError(f"path must be a ReferencePath, got {type(path).__name__}")
    p = _validate(merge_params(DEFAULT_PARAMS, params, "reference"))

    fns = _ReferenceFunctions(path)
    return ct.nlsys(
        fns.updfcn,
        fns.outfcn,
        inputs=list(INPUTS),
        outputs=list(OUTPUTS),
        states=list(STATES),
        name=name,
        params=p,
    )


def initial_s(path: ReferencePath, x: float, y: float) -> float:
    """Initial state of the block: the arc length of the path point nearest ``(x, y)``."""
    return path.project(x, y)
