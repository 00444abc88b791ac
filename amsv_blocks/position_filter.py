"""Position and velocity filter: a kinematic Kalman filter of GNSS fixes, dead-reckoning in outages.

Not in the paper. The state is the position over ground and the body-axis
velocity over ground, the heading is the navigation filter's
(``amsv_blocks.navigation``: compass and rate gyro), taken as known::

    x = [x, y, u, v]
    x' = u cos(psi) - v sin(psi),   y' = u sin(psi) + v cos(psi),   u' = w_u,   v' = w_v

    A(psi) = [[0, 0, c, -s],     G Q_c G^T = diag(0, 0, pf_q_u, pf_q_v)
              [0, 0, s,  c],
              [0, 0, 0,  0],
              [0, 0, 0,  0]]

The velocities are random walks in the body frame, so with no fix the
filter dead-reckons: the position runs on along the compass heading at the
last estimated speed and sway, and the covariance grows as dead reckoning's
does (with ``psi`` constant: ``P_xx(t) = P_xx + 2 t P_xu + t^2 P_uu + pf_q_u
t^3 / 3``, the velocity random walk's ``t^3``).

A fix reports the position ``a`` seconds ago (``a = t - t_fix + latency``,
the ``age`` of ``amsv_blocks.gnss``, known from the fix's time stamp); the
filter compares it with its own estimate propagated back over ``a``
(``p(t - a) = p(t) - a R(psi) [u, v]`` for this model)::

    z = H(a, psi) x + e,   H = [[1, 0, -a c,  a s],
                                [0, 1, -a s, -a c]],   E[e e^T] = pf_sigma_m^2 I per fix.

So the hold between fixes and the latency cost no bias on a straight.

The block is the continuous-time form (Kalman-Bucy, covariance as states):
the simulator is continuous-time and a state cannot jump at a fix. A fix
held over ``T_s = 1 / pf_rate_hz`` with variance ``pf_sigma_m^2`` carries the
information of a continuous measurement of density ``R_c = pf_sigma_m^2
T_s``, so::

    x_hat' = A x_hat + ok P H^T R_c^-1 (z - H x_hat)
    P'     = A P + P A^T + G Q_c G^T - ok P H^T R_c^-1 H P

with ``ok`` the receiver's ``gnss_ok`` (0 in an outage: pure prediction).
For a linear model with ``psi`` constant, ``x_hat`` and ``P`` are
polynomials in ``t`` during an outage (degree 1 and 3), which RK4
integrates exactly: the block's outage covariance is the discrete
prediction ``F P F^T + Q`` to rounding (``tests/test_position_filter.py``
checks it against ``filterpy``). The discrete filter at the fix rate, the
twin the block is the continuous limit of, is ``discrete_position_filter``
(``filterpy``) and ``cd_filter`` (this module's own, the same
recursion in numpy); the two agree to 1e-9 on the same fixes.

A gain limit, ``pf_tau_min_s`` (0.05 s): the correction term uses
``(pf_tau_min_s H P H^T + R_c)^-1`` in place of ``R_c^-1``, the gain of a
discrete update over ``pf_tau_min_s``. While ``H P H^T << R_c /
pf_tau_min_s`` (the standard receiver's 0.5 m^2 against 45 m^2) it is the
Kalman-Bucy filter; after an outage with an RTK fix (``R_c = 4e-5 m^2 s``
against ``P`` of metres squared) the plain gain ``P / R_c`` would be 1e5
1/s, and the RK4 step of 0.0125 s explodes on it; limited, the first fixes
pull the estimate in within about ``pf_tau_min_s``.

``pf_gate`` (0 = off): innovations larger than ``pf_gate`` standard
deviations of the predicted fix (``S = H P H^T + pf_sigma_m^2 I``, per
axis) are not used, the textbook innovation gate that rejects a multipath
jump.

Defaults (``DEFAULT_PARAMS``, per axis): ``pf_sigma_m = 1.5 m`` and
``pf_rate_hz = 1`` (the ``"gnss"`` level of ``amsv_blocks.gnss``: the
loops set them to the receiver's figures), ``pf_q_u = pf_q_v = 1e-3
m^2/s^3`` (a velocity random walk of 0.032 m/s per sqrt(s); the sway speed
of the supply vessel changes by 0.3 m/s entering a 300 m turn at 2.25 m/s
within about a minute). With them the steady position standard deviation is
0.46 m per axis against 1.5 m of white error per fix (the Gauss-Markov
wander passes: the filter cannot tell it from motion).
"""

from __future__ import annotations

import math

import numpy as np

from ._factory import Block, BlockSpec, compilable, make_block
from .navigation import van_loan
from .utils import check_positive, merge_params

__all__ = [
    "DEFAULT_PARAMS",
    "P_KEYS",
    "SPEC",
    "pf_model",
    "pf_update",
    "pf_output",
    "position_filter_block",
    "initial_covariance",
    "discrete_position_filter",
    "cd_filter",
    "dead_reckoning_covariance",
    "validate_params",
]

DEFAULT_PARAMS = {
    "pf_sigma_m": 1.5,  # white fix error the filter assumes, per axis (m)
    "pf_rate_hz": 1.0,  # fix rate the filter assumes (Hz)
    "pf_q_u": 1.0e-3,  # surge-velocity random-walk intensity (m^2/s^3)
    "pf_q_v": 1.0e-3,  # sway-velocity random-walk intensity (m^2/s^3)
    "pf_gate": 0.0,  # innovation gate (standard deviations), 0 = off
    "pf_tau_min_s": 0.05,  # shortest correction time (s): the gain is at most 1 / pf_tau_min_s
}

#: The covariance states, the upper triangle of the 4x4 ``P`` by rows.
P_KEYS = ("P00", "P01", "P02", "P03", "P11", "P12", "P13", "P22", "P23", "P33")
_IDX = ((0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3))


def validate_params(p: dict) -> dict:
    """Check the filter keys in place; ``ValueError`` names a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p`` with float values.
    """
    for key in ("pf_sigma_m", "pf_rate_hz", "pf_q_u", "pf_q_v"):
        p[key] = check_positive(key, p[key])
    p["pf_gate"] = check_positive("pf_gate", p["pf_gate"], allow_zero=True)
    p["pf_tau_min_s"] = check_positive("pf_tau_min_s", p["pf_tau_min_s"], allow_zero=True)
    return p


def _p(params):
    return validate_params(merge_params(DEFAULT_PARAMS, params, "pf"))


@compilable
def _A(psi):
    c = math.cos(psi)
    s = math.sin(psi)
    A = np.zeros((4, 4))
    A[0, 2] = c
    A[0, 3] = -s
    A[1, 2] = s
    A[1, 3] = c
    return A


@compilable
def _H(age, psi):
    c = math.cos(psi)
    s = math.sin(psi)
    H = np.zeros((2, 4))
    H[0, 0] = 1.0
    H[1, 1] = 1.0
    H[0, 2] = -age * c
    H[0, 3] = age * s
    H[1, 2] = -age * s
    H[1, 3] = -age * c
    return H


def pf_model(psi: float, age: float = 0.0, params: dict | None = None):
    """The filter's model at a heading and fix age, in textbook symbols.

    Parameters
    ----------
    psi : float
        Heading (rad).
    age : float
        Age of the fix (s).
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of ndarray
        ``A`` (4x4), ``GQG`` (``G Q_c G^T``, 4x4), ``H`` (2x4), ``R``
        (2x2, per fix), ``R_c`` (2x2, the continuous density ``R T_s``).
    """
    p = _p(params)
    GQG = np.diag([0.0, 0.0, p["pf_q_u"], p["pf_q_v"]])
    R = np.eye(2) * p["pf_sigma_m"] ** 2
    return _A(psi), GQG, _H(age, psi), R, R / p["pf_rate_hz"]


def pf_update(t, x, u, pf_sigma_m, pf_rate_hz, pf_q_u, pf_q_v, pf_gate, pf_tau_min_s):
    """Right-hand side: estimate and Riccati equation, gated by ``gnss_ok``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[x_hat, y_hat, u_hat, v_hat]`` then ``P_KEYS``.
    u : array_like
        ``[x_m, y_m, age, gnss_ok, psi_hat]``.
    pf_sigma_m, pf_rate_hz, pf_q_u, pf_q_v, pf_gate, pf_tau_min_s : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    # Scalar arithmetic throughout: the compiled backend runs block functions
    # without numba's allocator, so no array is made here.
    xh0, xh1, xh2, xh3 = x[0], x[1], x[2], x[3]
    p00, p01, p02, p03, p11, p12, p13, p22, p23, p33 = x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13]
    c = math.cos(u[4])
    s = math.sin(u[4])
    # x' = A x, P' = A P + P A^T + G Q G^T with A = [[0, 0, c, -s], [0, 0, s, c], 0, 0] (_A)
    dx0 = c * xh2 - s * xh3
    dx1 = s * xh2 + c * xh3
    dx2 = 0.0
    dx3 = 0.0
    # (A P) rows 0 and 1 (rows 2 and 3 are zero)
    a00, a01, a02, a03 = c * p02 - s * p03, c * p12 - s * p13, c * p22 - s * p23, c * p23 - s * p33
    a10, a11, a12, a13 = s * p02 + c * p03, s * p12 + c * p13, s * p22 + c * p23, s * p23 + c * p33
    d00, d01, d02, d03 = 2.0 * a00, a01 + a10, a02, a03
    d11, d12, d13 = 2.0 * a11, a12, a13
    d22, d23, d33 = pf_q_u, 0.0, pf_q_v
    if u[3] > 0.5:
        # H = [[1, 0, -a c, a s], [0, 1, -a s, -a c]] (_H)
        age = u[2]
        h02, h03, h12, h13 = -age * c, age * s, -age * s, -age * c
        rc = pf_sigma_m * pf_sigma_m / pf_rate_hz
        # P H^T (4 x 2)
        q00 = p00 + p02 * h02 + p03 * h03
        q10 = p01 + p12 * h02 + p13 * h03
        q20 = p02 + p22 * h02 + p23 * h03
        q30 = p03 + p23 * h02 + p33 * h03
        q01 = p01 + p02 * h12 + p03 * h13
        q11 = p11 + p12 * h12 + p13 * h13
        q21 = p12 + p22 * h12 + p23 * h13
        q31 = p13 + p23 * h12 + p33 * h13
        # S = H P H^T (2 x 2, symmetric)
        s00 = q00 + h02 * q20 + h03 * q30
        s01 = q01 + h02 * q21 + h03 * q31
        s11 = q11 + h12 * q21 + h13 * q31
        e0 = u[0] - (xh0 + h02 * xh2 + h03 * xh3)
        e1 = u[1] - (xh1 + h12 * xh2 + h13 * xh3)
        use = 1.0
        if pf_gate > 0.0:
            lim = pf_gate * pf_gate
            r = pf_sigma_m * pf_sigma_m
            if e0 * e0 > lim * (s00 + r) or e1 * e1 > lim * (s11 + r):
                use = 0.0
        # W = (pf_tau_min_s S + R_c)^-1: R_c^-1 while S << R_c / pf_tau_min_s (Kalman-Bucy),
        # S^-1 / pf_tau_min_s for a large P (a correction no faster than pf_tau_min_s).
        b00 = pf_tau_min_s * s00 + rc
        b01 = pf_tau_min_s * s01
        b11 = pf_tau_min_s * s11 + rc
        det = b00 * b11 - b01 * b01
        w00, w01, w11 = b11 / det, -b01 / det, b00 / det
        # K = P H^T W (4 x 2)
        k00, k01 = q00 * w00 + q01 * w01, q00 * w01 + q01 * w11
        k10, k11 = q10 * w00 + q11 * w01, q10 * w01 + q11 * w11
        k20, k21 = q20 * w00 + q21 * w01, q20 * w01 + q21 * w11
        k30, k31 = q30 * w00 + q31 * w01, q30 * w01 + q31 * w11
        dx0 = dx0 + use * (k00 * e0 + k01 * e1)
        dx1 = dx1 + use * (k10 * e0 + k11 * e1)
        dx2 = dx2 + use * (k20 * e0 + k21 * e1)
        dx3 = dx3 + use * (k30 * e0 + k31 * e1)
        # P' -= K (P H^T)^T
        d00 = d00 - use * (k00 * q00 + k01 * q01)
        d01 = d01 - use * (k00 * q10 + k01 * q11)
        d02 = d02 - use * (k00 * q20 + k01 * q21)
        d03 = d03 - use * (k00 * q30 + k01 * q31)
        d11 = d11 - use * (k10 * q10 + k11 * q11)
        d12 = d12 - use * (k10 * q20 + k11 * q21)
        d13 = d13 - use * (k10 * q30 + k11 * q31)
        d22 = d22 - use * (k20 * q20 + k21 * q21)
        d23 = d23 - use * (k20 * q30 + k21 * q31)
        d33 = d33 - use * (k30 * q30 + k31 * q31)
    return (dx0, dx1, dx2, dx3, d00, d01, d02, d03, d11, d12, d13, d22, d23, d33)


def pf_output(t, x, u):
    """Outputs: the estimates, the speed over ground and the position standard deviation.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        The states.
    u : array_like
        Unused.

    Returns
    -------
    tuple of float
        ``(x_hat, y_hat, u_hat, v_hat, U_hat, pos_std)``; ``pos_std =
        sqrt((P_xx + P_yy) / 2)`` (m).
    """
    return (x[0], x[1], x[2], x[3], math.hypot(x[2], x[3]), math.sqrt(max(0.5 * (x[4] + x[8]), 0.0)))


SPEC = BlockSpec(
    name="pf",
    states=("x_hat", "y_hat", "u_hat", "v_hat") + P_KEYS,
    inputs=("x_m", "y_m", "age", "gnss_ok", "psi_hat"),
    outputs=("x_hat", "y_hat", "u_hat", "v_hat", "U_hat", "pos_std"),
    defaults=DEFAULT_PARAMS,
    update=pf_update,
    output=pf_output,
    feedthrough={},
    validate=validate_params,
)


def position_filter_block(params: dict | None = None, name: str = "pf") -> Block:
    """The kinematic position filter as a ``control.NonlinearIOSystem`` (module docstring).

    States
    ------
    x_hat, y_hat : position estimate (m)
    u_hat, v_hat : body-axis velocity estimate over ground (m/s)
    P00 ... P33 : the covariance's upper triangle (``P_KEYS``; m^2, m^2/s, m^2/s^2)

    Inputs
    ------
    x_m, y_m : GNSS fix (m), held
    age : age of the fix (s)
    gnss_ok : 1 with a fix, 0 in an outage
    psi_hat : heading estimate (rad), from the navigation filter

    Outputs
    -------
    x_hat, y_hat, u_hat, v_hat : the estimates (m, m/s)
    U_hat : speed over ground ``hypot(u_hat, v_hat)`` (m/s)
    pos_std : position standard deviation ``sqrt(tr P_pos / 2)`` (m)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.
    name : str
        System name.

    Returns
    -------
    Block
    """
    return make_block(SPEC, params, name)


def initial_covariance(params: dict | None = None, speed_std: float = 0.1) -> dict:
    """A start covariance: one fix's variance in position, ``speed_std^2`` in velocity.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.
    speed_std : float
        Velocity standard deviation (m/s).

    Returns
    -------
    dict
        ``P_KEYS`` -> value.
    """
    p = _p(params)
    P = np.diag([p["pf_sigma_m"] ** 2] * 2 + [speed_std**2] * 2)
    return {key: float(P[i, j]) for key, (i, j) in zip(P_KEYS, _IDX)}


def dead_reckoning_covariance(P0, psi: float, t: float, params: dict | None = None) -> np.ndarray:
    """The covariance after ``t`` seconds of dead reckoning at a constant heading: ``F P0 F^T + Q``.

    Parameters
    ----------
    P0 : array_like
        4x4 covariance at the start.
    psi : float
        Heading (rad).
    t : float
        Time without fixes (s).
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    ndarray
        4x4 covariance (``F = expm(A t) = I + A t``, ``Q`` by van Loan's method).
    """
    A, GQG, _H, _R, _Rc = pf_model(psi, 0.0, params)
    F, Q = van_loan(A, GQG, t)
    return F @ np.asarray(P0, dtype=float) @ F.T + Q


def discrete_position_filter(x0, P0, params: dict | None = None):
    """The discrete twin at the fix rate as a ``filterpy.kalman.KalmanFilter``.

    Set ``F``, ``Q`` for each interval with ``van_loan(A(psi), GQG, T_s)``
    and ``H`` with the fix's age (``pf_model``); ``R = pf_sigma_m^2 I``.

    Parameters
    ----------
    x0 : array_like
        Initial ``[x, y, u, v]``.
    P0 : array_like
        Initial 4x4 covariance.
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    filterpy.kalman.KalmanFilter
    """
    from filterpy.kalman import KalmanFilter

    _A0, _GQG, _H0, R, _Rc = pf_model(0.0, 0.0, params)
    kf = KalmanFilter(dim_x=4, dim_z=2)
    kf.x = np.asarray(x0, dtype=float).reshape(4, 1).copy()
    kf.P = np.asarray(P0, dtype=float).copy()
    kf.R = R
    return kf


def cd_filter(x0, P0, fixes, psi, age, ok, params: dict | None = None):
    """The discrete filter at the fix rate (predict over ``T_s``, then update), in numpy.

    Parameters
    ----------
    x0 : array_like
        Initial ``[x, y, u, v]``.
    P0 : array_like
        Initial 4x4 covariance.
    fixes : array_like
        ``(n, 2)`` fixes.
    psi : array_like
        ``(n,)`` heading over each interval (rad).
    age : array_like
        ``(n,)`` age of each fix when it is used (s).
    ok : array_like
        ``(n,)`` 1 with a fix, 0 without (prediction only).
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    xs : ndarray
        ``(n, 4)`` posterior estimates.
    Ps : ndarray
        ``(n, 4, 4)`` posterior covariances (Joseph form, as filterpy).
    """
    p = _p(params)
    Ts = 1.0 / p["pf_rate_hz"]
    x = np.asarray(x0, dtype=float).copy()
    P = np.asarray(P0, dtype=float).copy()
    xs, Ps = [], []
    I4 = np.eye(4)
    for z, ps, a, k in zip(np.asarray(fixes, dtype=float), psi, age, ok):
        A, GQG, H, R, _Rc = pf_model(float(ps), float(a), p)
        F, Q = van_loan(A, GQG, Ts)
        x = F @ x
        P = F @ P @ F.T + Q
        if k:
            S = H @ P @ H.T + R
            K = P @ H.T @ np.linalg.inv(S)
            x = x + K @ (z - H @ x)
            IKH = I4 - K @ H
            P = IKH @ P @ IKH.T + K @ R @ K.T
        xs.append(x.copy())
        Ps.append(P.copy())
    return np.array(xs), np.array(Ps)

