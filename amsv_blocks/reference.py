"""The reference generator: the planned path as a block.

The block's only state is the path parameter ``s`` (arc length, m) of the
path point ``(x_p, y_p)``, driven by the update law (35)::

    s' = U cos(psi - gamma_p + beta_hat) + k1 sig^rho2(x_e)

and it outputs the path-following errors (3)::

    x_e =  (x - x_p) cos(gamma_p) + (y - y_p) sin(gamma_p)
    y_e = -(x - x_p) sin(gamma_p) + (y - y_p) cos(gamma_p)

The path is data
----------------
The path enters as parameters: the arrays of ``ReferencePath.as_arrays()``
under the keys ``PATH_KEYS`` (``path_length``, ``path_seg_s0``, ...),
evaluated by the compilable ``planning.path_table.evaluate_flat``. A new path is
new data, not a new block: ``simulate(loop, T, params=path_params(path))``.

``eps_reference`` (default 0, exact) smooths ``sig^rho2(x_e)`` of (35)
(``utils.sig_s``, metres); linearisation uses 0.05 m.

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

import numpy as np

from amsv_blocks._factory import Block, BlockSpec, compilable, make_block
from amsv_blocks.planning.path import ReferencePath
from amsv_blocks.planning.path_table import evaluate_flat
from amsv_blocks.utils import check_in_interval, check_positive, sig_s

__all__ = [
    "DEFAULT_PARAMS",
    "PATH_KEYS",
    "SPEC",
    "reference_block",
    "reference_update",
    "reference_output",
    "reference_point",
    "reference_signals",
    "path_params",
    "initial_s",
    "validate_params",
]

DEFAULT_PARAMS = {
    "k1": 0.5,  # along-track gain of (35) (m^(1 - rho2)/s); paper Section 6
    "rho2": 0.45,  # fractional power of (34) and (35), 0 < rho2 < 1 (-); paper Section 6
    "eps_reference": 0.0,  # smoothing width of sig^rho2(x_e) (m); 0 = exact (simulation)
}

#: Parameter keys of the path's data, in the order of ``ReferencePath.as_arrays()``.
PATH_KEYS = (
    "path_length",  # path length (m)
    "path_seg_s0",  # arc length at each segment's start (m)
    "path_theta0",  # tangent angle at each segment's start (rad)
    "path_h",  # knot spacing per segment (m)
    "path_nint",  # knot intervals per segment (integers)
    "path_koff",  # first knot index per segment (integers)
    "path_theta_coef",  # tangent-angle polynomial per segment (rad / m^p)
    "path_kappa_coef",  # curvature polynomial per segment (1/m^(p+1))
    "path_knot_x",  # knot positions east (m)
    "path_knot_y",  # knot positions north (m)
)
_ARRAY_KEYS = PATH_KEYS[1:]
_INT_KEYS = ("path_nint", "path_koff")

INPUTS = ["x", "y", "psi", "U", "beta_hat"]
OUTPUTS = ["s", "x_p", "y_p", "gamma_p", "kappa_p", "gamma_p_dot", "s_dot", "x_e", "y_e"]
STATES = ["s"]


def path_params(path: ReferencePath) -> dict:
    """The parameters that put ``path`` into a reference block (``PATH_KEYS``).

    Parameters
    ----------
    path : ReferencePath
        The planned path.

    Returns
    -------
    dict
        ``{"path_length": float, "path_seg_s0": ndarray, ...}``.

    Raises
    ------
    ValueError
        ``path`` is not a ``ReferencePath``.
    """
    if not isinstance(path, ReferencePath):
        raise ValueError(f"path must be a ReferencePath, got {type(path).__name__}")
    return dict(zip(PATH_KEYS, path.as_arrays()))


def validate_params(p: dict) -> dict:
    """Check the gains and the path data in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS`` and ``PATH_KEYS``.

    Returns
    -------
    dict
        ``p``: float gains, float arrays, int64 index arrays.
    """
    p["k1"] = check_positive("k1", p["k1"], allow_zero=True)
    p["rho2"] = check_in_interval("rho2", p["rho2"], 0.0, 1.0)
    p["eps_reference"] = check_positive("eps_reference", p["eps_reference"], allow_zero=True)
    if p["path_length"] is None:
        raise ValueError("reference: no path given; build the block with reference_block(path)")
    p["path_length"] = check_positive("path_length", p["path_length"])
    for key in _ARRAY_KEYS:
        a = np.asarray(p[key])
        want = 2 if key.endswith("_coef") else 1
        if a.ndim != want or a.size == 0 or not np.all(np.isfinite(a)):
            raise ValueError(f"parameter {key!r} must be a finite {want}-D array (ReferencePath.as_arrays()), got {p[key]!r}")
        if key in _INT_KEYS:
            ai = a.astype(np.int64)
            if not np.array_equal(ai, a):
                raise ValueError(f"parameter {key!r} must hold integers, got {p[key]!r}")
            p[key] = ai
        else:
            p[key] = np.ascontiguousarray(a, dtype=float)
    nseg = p["path_seg_s0"].shape[0]
    for key in ("path_theta0", "path_h", "path_nint", "path_koff", "path_theta_coef", "path_kappa_coef"):
        if p[key].shape[0] != nseg:
            raise ValueError(f"parameter {key!r} has {p[key].shape[0]} rows, the path has {nseg} segments")
    if p["path_knot_x"].shape != p["path_knot_y"].shape:
        raise ValueError("parameters 'path_knot_x' and 'path_knot_y' must have the same length")
    return p


@compilable
def reference_point(
    s, x, y, psi, U, beta_hat, k1, rho2, eps_reference,
    path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff,
    path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y,
):
    """Everything the block computes at one instant, from the path's arrays.

    Parameters
    ----------
    s : float
        Path parameter (m), clamped to ``[0, path_length]``.
    x, y, psi, U, beta_hat : float
        Vessel position (m), heading (rad), speed (m/s), sideslip estimate (rad).
    k1, rho2, eps_reference : float
        Gain, exponent and smoothing width of (35).
    path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff, path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y : float or ndarray
        The path (``PATH_KEYS``).

    Returns
    -------
    tuple of float
        ``(s, x_p, y_p, gamma_p, kappa_p, gamma_p_dot, s_dot, x_e, y_e)``.
    """
    L = path_length
    sc = 0.0 if s <= 0.0 else (L if s >= L else s)
    xp, yp, gp, kp = evaluate_flat(
        sc, L, path_seg_s0, path_theta0, path_h, path_nint, path_koff,
        path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y,
    )
    # plain floats: numpy scalars would slow every block downstream (Python backend)
    xp, yp, gp, kp = float(xp), float(yp), float(gp), float(kp)
    dx = x - xp
    dy = y - yp
    c = math.cos(gp)
    sn = math.sin(gp)
    x_e = dx * c + dy * sn  # (3)
    y_e = -dx * sn + dy * c  # (3)
    s_dot = U * math.cos(psi - gp + beta_hat) + k1 * sig_s(x_e, rho2, eps_reference)  # (35)
    # Never past the ends (see the module docstring).
    if (sc <= 0.0 and s_dot < 0.0) or (sc >= L and s_dot > 0.0):
        s_dot = 0.0
    return sc, xp, yp, gp, kp, kp * s_dot, s_dot, x_e, y_e


@compilable
def reference_update(
    t, x, u, k1, rho2, eps_reference,
    path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff,
    path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y,
):
    """``(s',)`` of (35).

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[s]``.
    u : array_like
        ``[x, y, psi, U, beta_hat]``.
    k1, rho2, eps_reference : float
        Gain, exponent and smoothing width of (35).
    path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff, path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y : float or ndarray
        The path (``PATH_KEYS``).

    Returns
    -------
    tuple of float
    """
    out = reference_point(
        x[0], u[0], u[1], u[2], u[3], u[4], k1, rho2, eps_reference,
        path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff,
        path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y,
    )
    return (out[6],)


@compilable
def reference_output(
    t, x, u, k1, rho2, eps_reference,
    path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff,
    path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y,
):
    """The outputs, in the order of ``OUTPUTS``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[s]``.
    u : array_like
        ``[x, y, psi, U, beta_hat]``.
    k1, rho2, eps_reference : float
        Gain, exponent and smoothing width of (35).
    path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff, path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y : float or ndarray
        The path (``PATH_KEYS``).

    Returns
    -------
    tuple of float
    """
    return reference_point(
        x[0], u[0], u[1], u[2], u[3], u[4], k1, rho2, eps_reference,
        path_length, path_seg_s0, path_theta0, path_h, path_nint, path_koff,
        path_theta_coef, path_kappa_coef, path_knot_x, path_knot_y,
    )


SPEC = BlockSpec(
    name="reference",
    states=tuple(STATES),
    inputs=tuple(INPUTS),
    outputs=tuple(OUTPUTS),
    defaults={**DEFAULT_PARAMS, **dict.fromkeys(PATH_KEYS)},
    update=reference_update,
    output=reference_output,
    feedthrough={
        "gamma_p_dot": ("x", "y", "psi", "U", "beta_hat"),
        "s_dot": ("x", "y", "psi", "U", "beta_hat"),
        "x_e": ("x", "y"),
        "y_e": ("x", "y"),
    },
    validate=validate_params,
    data=_ARRAY_KEYS,
    smoothing={"eps_reference": 0.05},  # m: x_e is smooth beyond a few cm
    state_rates={"s": "s_dot"},  # the update is the output s_dot: one path lookup per evaluation
)


def reference_signals(path: ReferencePath, s, x, y, psi, U, beta_hat, k1, rho2):
    """Everything the block computes at one instant, for a path object (plain floats).

    Parameters
    ----------
    path : ReferencePath
        The path.
    s, x, y, psi, U, beta_hat : float
        Path parameter and vessel signals (see ``reference_point``).
    k1, rho2 : float
        Gain and exponent of (35).

    Returns
    -------
    tuple
        ``(s, x_p, y_p, gamma_p, kappa_p, gamma_p_dot, s_dot, x_e, y_e)``
        with ``s`` clamped to ``[0, path.length]``.
    """
    p = validate_params({**DEFAULT_PARAMS, "k1": k1, "rho2": rho2, **path_params(path)})
    args = [p[k] for k in PATH_KEYS]
    out = reference_point(float(s), float(x), float(y), float(psi), float(U), float(beta_hat), p["k1"], p["rho2"], 0.0, *args)
    return tuple(float(v) for v in out)


def reference_block(path: ReferencePath, params: dict | None = None, name: str = "reference") -> Block:
    """The planned path as a ``control.NonlinearIOSystem`` (update law (35)).

    The path becomes the block's data parameters (``path_params``);
    everything that changes between runs is a parameter (a new path
    included), an input or the initial state (use ``initial_s`` for
    the latter).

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
        Overrides of ``DEFAULT_PARAMS`` (``k1``, ``rho2``, ``eps_reference``).
        ``rho2`` is the same quantity as in the LOS law (34), so one value
        serves both.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        ``path`` is not a ``ReferencePath``, a parameter is out of range,
        or a key is unknown.
    """
    data = path_params(path)
    if params:
        unknown = sorted(set(params) - set(DEFAULT_PARAMS))
        if unknown:
            raise ValueError(f"{name}: unknown parameter(s) {unknown}; known: {sorted(DEFAULT_PARAMS)} (the path is the path argument)")
    return make_block(SPEC, {**data, **(params or {})}, name)


def initial_s(path: ReferencePath, x: float, y: float) -> float:
    """Initial state of the block: the arc length of the path point nearest ``(x, y)``.

    Parameters
    ----------
    path : ReferencePath
        The path.
    x, y : float
        Position (m).

    Returns
    -------
    float
        ``s`` (m).
    """
    return path.project(x, y)
