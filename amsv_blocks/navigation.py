"""Heading / yaw-rate navigation filter: a Kalman-Bucy filter and its filterpy twin.

Not in the paper (its controllers see the true ``psi`` and ``r``). The ship
carries a gyro compass (heading) and a rate gyro (yaw rate, with a slowly
varying bias); this module fuses them. The model, in textbook symbols::

    x = [psi, r, b]        psi' = r,  r' = w_r,  b' = w_b
    z = [psi_m, r_m]       psi_m = psi + v_psi,  r_m = r + b + v_r

    x' = A x + G w,   z = C x + v,   E[w w^T] = Q_c delta,  E[v v^T] = R_c delta

    A = [[0, 1, 0],      G = [[0, 0],     C = [[1, 0, 0],
         [0, 0, 0],           [1, 0],          [0, 1, 1]]
         [0, 0, 0]]           [0, 1]]

    Q_c = diag(nav_q_r, nav_q_b),   R_c = diag(nav_sigma_psi^2, nav_sigma_r^2)

The yaw rate is a random walk (the filter does not know the ship's yaw
dynamics or the controller's moment: it stays a pure sensor block), the
bias a random walk. The pair ``(A, C)`` is observable: ``psi`` is measured,
``r = psi'`` and then ``b = r_m - r``.

* ``nav_filter_block``: the continuous-time steady-state Kalman-Bucy
  filter ``x_hat' = A x_hat + L (z - C x_hat)``, ``L = P C^T R_c^-1`` with
  ``P`` from the continuous algebraic Riccati equation
  ``A P + P A^T - P C^T R_c^-1 C P + G Q_c G^T = 0``. The gain entries
  are derived parameters of the block (``nav_L00 ... nav_L21``) that its
  validator recomputes from the four intensities wherever parameters enter
  (the factory, ``simulate(..., params=...)``), so an intensity changed at
  simulation time changes the gain. The heading innovation is wrapped (``wrap_angle``) so a
  compass reading crossing +-pi is followed the short way round.
* ``discrete_nav_filter``: the sampled-data reference, a
  ``filterpy.kalman.KalmanFilter`` with ``F = expm(A dt)``, ``Q`` by van
  Loan's method and ``R = R_c / dt``; as ``dt -> 0`` its steady-state gain
  ``K / dt`` tends to ``L`` (first order in ``dt``).
* ``sensor_noise``: seeded measurement-noise sequences for a time grid,
  variance ``nav_sigma^2 / dt`` as ``amsv_blocks.waves.white_noise``,
  so that a held sequence has the spectral density ``R_c``.

Defaults (``DEFAULT_PARAMS``; see ``docs/navigation.md``): the noise
intensities are spectral densities; a sequence sampled every ``dt`` has the
standard deviation ``sigma / sqrt(dt)``.

* ``nav_sigma_psi = 0.1 deg sqrt(s)``: 0.32 deg per sample at 10 Hz, 0.1 deg
  at 1 Hz, inside the 0.1-0.5 deg (RMS) of marine gyro compasses;
* ``nav_sigma_r = 0.01 deg/s sqrt(s)`` (an angle random walk of
  0.6 deg/sqrt(h), a mid-grade MEMS rate gyro): 0.032 deg/s per sample at 10 Hz;
* ``nav_q_r = 1e-5 rad^2/s^3``: yaw acceleration density ``3.2e-3 rad/s^2/sqrt(Hz)``.
  It sets the rate estimate's bandwidth, ``sqrt(nav_q_r) / nav_sigma_r
  = 18 rad/s``. The wave-frequency yaw acceleration of the supply vessel
  (``wave_gain_yaw / m33 ~ 6e-4 rad/s^2`` per metre of the shaping filter)
  would suggest ``1e-6``, but the yaw acceleration in the closed loop is
  the controller's: with ``1e-6`` (5.7 rad/s) the TSM heading loop
  (``a = 5 1/s``) and the FGO (``lambda5 = 10``) fed with ``r_hat``
  diverge within 12 s, with ``3e-6`` (9.9 rad/s) they ring (the rate
  error grows to 1.1 deg/s RMS); ``1e-5`` keeps the lag ``1/18 s`` well
  inside their bandwidth (``docs/navigation.md``);
* ``nav_q_b = 1e-10 rad^2/s^3``: bias random walk ``1e-5 rad/s/sqrt(s)``,
  pessimistic for a MEMS gyro in a ship's thermal environment; it makes
  the filter learn a bias within about a minute (slowest pole 0.073 1/s).

With these the steady-state standard deviations are 0.038 deg (heading),
0.043 deg/s (rate) and 0.0029 deg/s (bias); the filter poles are
``-0.073 +- 0.019j`` (heading / bias) and ``-18.1`` 1/s (rate).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_positive, merge_params, wrap_s

__all__ = [
    "DEFAULT_PARAMS",
    "GAIN_KEYS",
    "SPEC",
    "nav_model",
    "continuous_gain",
    "van_loan",
    "discrete_nav_filter",
    "nav_filter_block",
    "nav_update",
    "nav_output",
    "validate_params",
    "sensor_noise",
]

_DEG = math.pi / 180.0

DEFAULT_PARAMS = {
    "nav_sigma_psi": 0.1 * _DEG,  # compass noise density (rad sqrt(s)); 0.32 deg RMS at 10 Hz
    "nav_sigma_r": 0.01 * _DEG,  # rate-gyro noise density (rad/s sqrt(s)); 0.032 deg/s RMS at 10 Hz
    "nav_q_r": 1.0e-5,  # yaw-rate random-walk intensity (rad^2/s^3)
    "nav_q_b": 1.0e-10,  # gyro-bias random-walk intensity (rad^2/s^3)
}

_NOISE_KEYS = tuple(DEFAULT_PARAMS)

#: The block's derived parameters: the steady-state gain ``L`` (3x2) by entry,
#: recomputed by ``validate_params`` from the intensities (never set them).
GAIN_KEYS = ("nav_L00", "nav_L01", "nav_L10", "nav_L11", "nav_L20", "nav_L21")


def _validated(params: dict | None, block: str = "nav") -> dict:
    p = merge_params(DEFAULT_PARAMS, params, block)
    for key in _NOISE_KEYS:
        p[key] = check_positive(key, p[key])
    return p


def nav_model(params: dict | None = None):
    """The filter's model in textbook symbols: ``A, G, C, Q_c, R_c``.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of ndarray
        ``A`` (3x3), ``G`` (3x2), ``C`` (2x3), ``Q_c`` (2x2), ``R_c`` (2x2).

    Raises
    ------
    ValueError
        A non-positive or non-finite intensity, or an unknown key (named).
    """
    p = _validated(params)
    return _model(p["nav_sigma_psi"], p["nav_sigma_r"], p["nav_q_r"], p["nav_q_b"])


def _model(sigma_psi, sigma_r, q_r, q_b):
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    G = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    Qc = np.diag([q_r, q_b])
    Rc = np.diag([sigma_psi**2, sigma_r**2])
    return A, G, C, Qc, Rc


def continuous_gain(params: dict | None = None):
    """Steady-state Kalman-Bucy gain ``L`` and error covariance ``P``.

    ``P`` solves ``A P + P A^T - P C^T R_c^-1 C P + G Q_c G^T = 0``
    (``scipy.linalg.solve_continuous_are`` on the dual problem) and
    ``L = P C^T R_c^-1``.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    L : ndarray
        3x2 gain (columns: heading innovation, rate innovation).
    P : ndarray
        3x3 steady-state estimation-error covariance of ``[psi, r, b]``.
    """
    return _gain(*nav_model(params))


def _gain(A, G, C, Qc, Rc):
    P = scipy.linalg.solve_continuous_are(A.T, C.T, G @ Qc @ G.T, Rc)
    P = 0.5 * (P + P.T)
    L = P @ C.T @ np.linalg.inv(Rc)
    return L, P


def validate_params(p: dict) -> dict:
    """Check the intensities and (re)compute the gain keys, in place.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS`` (the gain keys, if present, are
        overwritten).

    Returns
    -------
    dict
        ``p`` with float intensities and the ``GAIN_KEYS`` of their
        steady-state gain.

    Raises
    ------
    ValueError
        A non-positive or non-finite intensity (named).
    """
    for key in _NOISE_KEYS:
        p[key] = check_positive(key, p[key])
    L, _P = _gain(*_model(p["nav_sigma_psi"], p["nav_sigma_r"], p["nav_q_r"], p["nav_q_b"]))
    for key, value in zip(GAIN_KEYS, L.ravel()):
        p[key] = float(value)
    return p


def van_loan(A, GQGt, dt):
    """Exact discretisation ``F = expm(A dt)``, ``Q = int_0^dt e^(A s) G Q_c G^T e^(A^T s) ds``.

    Van Loan (1978): ``expm([[-A, GQG^T], [0, A^T]] dt) = [[., M12], [0, M22]]``,
    ``F = M22^T``, ``Q = F M12``.

    Parameters
    ----------
    A : array_like
        Continuous-time system matrix (n x n).
    GQGt : array_like
        Process-noise intensity ``G Q_c G^T`` (n x n).
    dt : float
        Sample time (s).

    Returns
    -------
    F : ndarray
        State transition matrix.
    Q : ndarray
        Discrete process-noise covariance (symmetrised).
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = GQGt
    M[n:, n:] = A.T
    E = scipy.linalg.expm(M * dt)
    F = E[n:, n:].T
    Q = F @ E[:n, n:]
    return F, 0.5 * (Q + Q.T)


def discrete_nav_filter(dt: float, params: dict | None = None):
    """The sampled-data twin of ``nav_filter_block`` as a filterpy ``KalmanFilter``.

    ``F = expm(A dt)``, ``Q`` by ``van_loan``, ``H = C``, ``R = R_c / dt``
    (a measurement averaged over ``dt`` of noise with density ``R_c``); the
    initial ``x`` is zero and ``P`` the continuous steady-state covariance.
    Its innovation is the plain ``z - H x`` of filterpy: pass headings
    unwrapped (or pre-wrap ``z[0]`` against ``x[0]``).

    Parameters
    ----------
    dt : float
        Sample time (s), ``> 0``.
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    filterpy.kalman.KalmanFilter
        ``dim_x = 3`` (``psi, r, b``), ``dim_z = 2`` (``psi_m, r_m``).
    """
    from filterpy.kalman import KalmanFilter

    dt = check_positive("dt", dt)
    A, G, C, Qc, Rc = nav_model(params)
    _L, P = continuous_gain(params)
    kf = KalmanFilter(dim_x=3, dim_z=2)
    kf.F, kf.Q = van_loan(A, G @ Qc @ G.T, dt)
    kf.H = C.copy()
    kf.R = Rc / dt
    kf.x = np.zeros((3, 1))
    kf.P = P.copy()
    return kf


@compilable
def nav_update(t, x, u, nav_L00, nav_L01, nav_L10, nav_L11, nav_L20, nav_L21):
    """Right-hand side of the Kalman-Bucy filter, heading innovation wrapped.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[psi_hat, r_hat, b_hat]``.
    u : array_like
        ``[psi_m, r_m]``.
    nav_L00, nav_L01, nav_L10, nav_L11, nav_L20, nav_L21 : float
        The gain ``L`` by entry (derived parameters).

    Returns
    -------
    tuple of float
    """
    e_psi = wrap_s(u[0] - x[0])
    e_r = u[1] - x[1] - x[2]
    return (
        x[1] + nav_L00 * e_psi + nav_L01 * e_r,
        nav_L10 * e_psi + nav_L11 * e_r,
        nav_L20 * e_psi + nav_L21 * e_r,
    )


@compilable
def nav_output(t, x, u):
    """Outputs ``(psi_hat, r_hat)``: states only.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[psi_hat, r_hat, b_hat]``.
    u : array_like
        Unused.

    Returns
    -------
    tuple of float
    """
    return (x[0], x[1])


SPEC = BlockSpec(
    name="nav",
    states=("psi_hat", "r_hat", "b_hat"),
    inputs=("psi_m", "r_m"),
    outputs=("psi_hat", "r_hat"),
    defaults={**DEFAULT_PARAMS, **validate_params(dict(DEFAULT_PARAMS))},
    update=nav_update,
    output=nav_output,
    feedthrough={},
    validate=validate_params,
)


def nav_filter_block(params: dict | None = None, name: str = "nav") -> Block:
    """Steady-state Kalman-Bucy heading / yaw-rate filter as a ``NonlinearIOSystem``.

    ::

        e_psi = wrap(psi_m - psi_hat),   e_r = r_m - r_hat - b_hat
        psi_hat' = r_hat + L00 e_psi + L01 e_r
        r_hat'   =         L10 e_psi + L11 e_r
        b_hat'   =         L20 e_psi + L21 e_r

    with ``L`` from ``continuous_gain`` (module docstring for the model).

    States
    ------
    psi_hat : heading estimate (rad), integrated unwrapped
    r_hat : yaw-rate estimate (rad/s)
    b_hat : rate-gyro bias estimate (rad/s)

    Inputs
    ------
    psi_m : compass heading (rad)
    r_m : rate-gyro reading (rad/s)

    Outputs
    -------
    psi_hat, r_hat : the estimates (rad, rad/s)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``nav_sigma_psi``,
        ``nav_sigma_r``, ``nav_q_r``, ``nav_q_b``). The gain keys
        ``GAIN_KEYS`` are derived from them by the validator, here and
        at simulation time (``simulate(..., params=...)``).
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive or non-finite intensity, a gain key given, or an
        unknown key (named).
    """
    derived = sorted(set(params or {}) & set(GAIN_KEYS))
    if derived:
        raise ValueError(f"{name}: {derived} are derived from the noise intensities {list(_NOISE_KEYS)}; set those instead")
    return make_block(SPEC, params, name)


def sensor_noise(T, seed, params: dict | None = None) -> dict:
    """Seeded compass and rate-gyro noise on a uniform time grid.

    Independent samples ``N(0, nav_sigma_psi^2 / dt)`` and
    ``N(0, nav_sigma_r^2 / dt)`` per time point (held over each step by the
    simulator, a spectral density ``R_c`` well below ``1/dt``), as
    ``amsv_blocks.waves.white_noise`` does for the sea.

    Parameters
    ----------
    T : array_like
        Uniform, strictly increasing time grid (s), at least 2 points.
    seed : int or numpy.random.SeedSequence
        Seed of ``numpy.random.default_rng``; required.
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``{"psi": ndarray (rad), "r": ndarray (rad/s)}``, each of ``len(T)``.

    Raises
    ------
    ValueError
        A bad grid, a missing seed or a bad intensity (named).
    """
    from .waves import white_noise

    p = _validated(params)
    W = white_noise(T, n_channels=2, seed=seed)
    return {"psi": p["nav_sigma_psi"] * W[0], "r": p["nav_sigma_r"] * W[1]}
